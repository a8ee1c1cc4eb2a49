# The Pi cross build (build-pi/, preset pi) checked from the default build: its programs are ARM ELF
# files and pass their tests under qemu-arm, and the ARM hostd trains against the ARM brat-node on
# the native gaitlab-emu's devices. It needs build-pi to exist (tools/test builds it first), hence its
# own label: `ctest -L integration` passes without the Pi tree, `-L pi_qemu` checks it.
find_program(GAITLAB_QEMU_ARM qemu-arm)
if(NOT GAITLAB_QEMU_ARM)
  # Not fatal for the configure: the test itself fails and says what to install.
  set(GAITLAB_QEMU_ARM "")
endif()
gaitlab_add_test(test_pi_qemu LABEL pi_qemu
  SOURCES test_pi_qemu.cpp
  LIBS nlohmann_json::nlohmann_json Threads::Threads)
target_include_directories(test_pi_qemu PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_pi_qemu PRIVATE
  GAITLAB_PI_BUILD_DIR="${PROJECT_SOURCE_DIR}/build-pi"
  GAITLAB_QEMU_ARM="${GAITLAB_QEMU_ARM}"
  GAITLAB_ARM_SYSROOT="/usr/arm-linux-gnueabihf")
# The rig's device emulator is the native one.
add_dependencies(test_pi_qemu gaitlab-emu)
