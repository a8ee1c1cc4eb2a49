# The node core: handshake, heartbeat watchdog, limits, command execution, sampling. Portable
# C++14 behind firmware/core/hal.hpp; the Mega firmware, the Pi program and the emulator link it.
add_library(gaitlab_node STATIC node.cpp)
target_link_libraries(gaitlab_node PUBLIC gaitlab_common)
set_target_properties(gaitlab_node PROPERTIES CXX_STANDARD ${GAITLAB_FREESTANDING_STD} CXX_EXTENSIONS ON)
if(NOT GAITLAB_AVR)
  target_compile_options(gaitlab_node PRIVATE -fno-exceptions -fno-rtti)
endif()
