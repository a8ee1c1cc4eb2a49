# tests for docs/brat.md parts: the device emulations (sim/devices/)
gaitlab_add_test(test_devices LABEL unit
  SOURCES ssc32_emulator_test.cpp mpu6050_registers_test.cpp i2c_socket_test.cpp
  LIBS gaitlab_sim_devices)

# brat-node's SSC-32 driver against the emulated controller and its reply faults.
gaitlab_add_test(test_devices_ssc32_driver LABEL unit
  SOURCES ssc32_driver_against_emulator_test.cpp
  LIBS gaitlab_sim_devices gaitlab_pi)
