# brat-node, the Raspberry Pi program (docs/brat.md). Linux + the standard library + nlohmann_json
# + CLI11 only (it cross-compiles for arm-linux-gnueabihf): no ODE, no Eigen, nothing from sim/ or host/.
find_package(CLI11 REQUIRED)

# The product: what runs on a real robot's path, from the command line to the devices and the host.
add_library(gaitlab_pi STATIC
  brat_config.cpp
  byte_link.cpp
  ssc32_driver.cpp
  i2c_bus.cpp
  mpu6050.cpp
  brat_hal.cpp
  host_link.cpp
  tcp_host_link.cpp
  cli_options.cpp)
target_link_libraries(gaitlab_pi PUBLIC gaitlab_node gaitlab_common gaitlab_secret_file
  gaitlab_posix_serial nlohmann_json::nlohmann_json PRIVATE CLI11::CLI11)

# The link's shared secret, read by brat-node and by hostd alike (one reader, one set of rules);
# the standard library only, so hostd takes nothing else of brat-node with it.
add_library(gaitlab_secret_file STATIC secret_file.cpp)
target_include_directories(gaitlab_secret_file PUBLIC ${PROJECT_SOURCE_DIR})

# In-memory stand-ins for the BRAT's devices (fakes/): the self-test and tests/pi drive the real
# driver code with them.
add_subdirectory(fakes)

# `brat-node --self-test`: the product's code paths against the fakes, on whatever CPU runs it.
add_library(gaitlab_pi_self_test STATIC self_test.cpp)
target_link_libraries(gaitlab_pi_self_test PUBLIC gaitlab_pi PRIVATE gaitlab_pi_fakes)

add_executable(brat-node main.cpp)
target_link_libraries(brat-node PRIVATE gaitlab_pi gaitlab_pi_self_test)
install(TARGETS brat-node RUNTIME DESTINATION bin)
install(FILES brat.json DESTINATION share/gaitlab)
# GCC on 32-bit ARM notes an ABI change of GCC 7.1 for every std::map iterator it passes; the note
# is about linking against code built before 2017 and says nothing about ours.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(gaitlab_pi PUBLIC -Wno-psabi)
endif()
