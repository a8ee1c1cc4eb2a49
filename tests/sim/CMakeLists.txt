# tests/sim: the Mega model (steppers, accelerometer, tilt), the in-process emulator, and the pty
# program gaitlab-emu.
gaitlab_add_test(test_sim LABEL unit SOURCES test_mega_model.cpp test_emulator.cpp
                 LIBS gaitlab_sim_mega gaitlab_emu)
gaitlab_add_test(test_emu_pty LABEL integration SOURCES test_emu_pty.cpp LIBS gaitlab_common)
add_dependencies(test_emu_pty gaitlab-emu)
