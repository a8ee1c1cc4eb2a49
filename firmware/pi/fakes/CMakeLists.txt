# Fakes of the BRAT's devices in memory, for the self-test and the tests: an SSC-32 that answers its
# command set at once (fake_ssc32), a ByteLink that hands each written line to a responder
# (scripted_link.hpp) and an MPU6050 register file on an I2C bus (fake_i2c_bus.hpp). Nothing here is
# on a robot's path; the byte-level emulations with timing are sim/devices'.
add_library(gaitlab_pi_fakes STATIC fake_ssc32.cpp)
target_link_libraries(gaitlab_pi_fakes PUBLIC gaitlab_pi)
