# tests/sim: the Mega model (the firmware's StepperBank on its coils, accelerometer, tilt), the
# in-process emulator (Mega and BRAT HALs), and the pty program gaitlab-emu.
gaitlab_add_test(test_sim LABEL unit SOURCES test_mega_model.cpp test_push_schedule.cpp test_emulator.cpp test_brat_sim_hal.cpp
                 LIBS gaitlab_sim_mega gaitlab_emu)
gaitlab_add_test(test_emu_pty LABEL integration SOURCES test_emu_pty.cpp LIBS gaitlab_common)
add_dependencies(test_emu_pty gaitlab-emu)
