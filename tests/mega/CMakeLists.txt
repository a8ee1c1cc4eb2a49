# The Mega firmware's driver logic on the host (firmware/mega, gaitlab_mega_logic) against a fake TWI
# bus and slave and fake time, its CAPABILITIES against the emulator's robot, and tools/flash-mega
# with --dry-run, a missing port and a failing avrdude (a shell script, no board needed).
gaitlab_add_test(test_mega LABEL unit
  SOURCES test_ring_serial_clock.cpp test_twi_adxl345.cpp test_stepper_bank.cpp test_sensor_guard.cpp
          test_flash_mega.cpp
  LIBS gaitlab_mega_logic gaitlab_node)
