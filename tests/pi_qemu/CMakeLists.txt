# The Pi cross build (build-pi/, preset pi) checked from the default build: its programs are ARM ELF
# files and pass their tests under qemu-arm. It needs build-pi to exist: tools/test builds it first.
find_program(GAITLAB_QEMU_ARM qemu-arm)
if(NOT GAITLAB_QEMU_ARM)
  # Not fatal for the configure: the test itself fails and says what to install.
  set(GAITLAB_QEMU_ARM "")
endif()
gaitlab_add_test(test_pi_qemu LABEL integration
  SOURCES test_pi_qemu.cpp
  LIBS Threads::Threads)
target_include_directories(test_pi_qemu PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_pi_qemu PRIVATE
  GAITLAB_PI_BUILD_DIR="${PROJECT_SOURCE_DIR}/build-pi"
  GAITLAB_QEMU_ARM="${GAITLAB_QEMU_ARM}"
  GAITLAB_ARM_SYSROOT="/usr/arm-linux-gnueabihf")
