# Byte-level device emulations (docs/brat.md): the SSC-32 command set, the MPU6050 register file and
# the unix socket that serves I2C transactions to brat-node. Plain POSIX; no physics here.
add_library(gaitlab_sim_devices STATIC
  ssc32_emulator.cpp
  mpu6050_registers.cpp
  i2c_socket_server.cpp
  i2c_socket_client.cpp)
target_include_directories(gaitlab_sim_devices PUBLIC ${PROJECT_SOURCE_DIR})
