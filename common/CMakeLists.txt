# The wire protocol: framing, CRC, messages. Freestanding C++14 (no STL, no heap, no exceptions);
# the AVR firmware, the Pi program, the emulator and hostd all link this one library.
add_library(gaitlab_common STATIC cobs.cpp frame.cpp messages.cpp hmac_sha256.cpp)
target_include_directories(gaitlab_common PUBLIC ${PROJECT_SOURCE_DIR})
set_target_properties(gaitlab_common PROPERTIES CXX_STANDARD ${GAITLAB_FREESTANDING_STD} CXX_EXTENSIONS ON)
if(NOT GAITLAB_AVR)
  target_compile_options(gaitlab_common PRIVATE -fno-exceptions -fno-rtti)
endif()

# What the Linux programs (hostd, brat-node) share beyond the wire: not freestanding, not on the AVR.
if(NOT GAITLAB_AVR)
  add_subdirectory(posix)
endif()
