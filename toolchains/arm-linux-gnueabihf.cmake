# Cross toolchain for the Raspberry Pi 3 (32-bit Raspberry Pi OS, armhf) with Debian 12's
# g++-arm-linux-gnueabihf (12.2); qemu-user's qemu-arm runs the results on the build machine.
# The top-level CMakeLists sees CMAKE_SYSTEM_PROCESSOR arm on Linux and sets GAITLAB_PI: the Pi build
# holds the protocol, the node core, brat-node, hostd without the simulator and the tests that need no ODE.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(GAITLAB_ARM_TRIPLE arm-linux-gnueabihf)
set(GAITLAB_ARM_SYSROOT /usr/${GAITLAB_ARM_TRIPLE})
find_program(CMAKE_C_COMPILER ${GAITLAB_ARM_TRIPLE}-gcc REQUIRED)
find_program(CMAKE_CXX_COMPILER ${GAITLAB_ARM_TRIPLE}-g++ REQUIRED)

# ARMv7-A with NEON/VFPv4, hard float: the Pi 2's Cortex-A7 and the Pi 3's Cortex-A53 (in AArch32)
# both have it, and it is the same hard-float ABI as the sysroot's libraries (which Debian builds for
# armv7-a+fp). Not for the ARMv6 Pi 1 / Zero.
# -idirafter /usr/include: the header-only libraries (Boost, nlohmann-json, Catch2, CLI11, Eigen) are only
# installed for the build machine; searching /usr/include *after* the ARM sysroot keeps the ARM glibc
# and libstdc++ headers in charge, and because the compiler then reports /usr/include as an implicit
# directory, CMake drops the -isystem /usr/include that the imported targets would otherwise add.
# -Wno-psabi: GCC notes an ABI change from GCC 7.1 for some std:: types on ARM; nothing here crosses an
# ABI boundary to code built by a GCC that old.
set(_gaitlab_arm_flags "-march=armv7-a -mfpu=neon-vfpv4 -mfloat-abi=hard -Wno-psabi -idirafter /usr/include")
set(CMAKE_C_FLAGS_INIT "${_gaitlab_arm_flags}")
set(CMAKE_CXX_FLAGS_INIT "${_gaitlab_arm_flags}")

set(CMAKE_FIND_ROOT_PATH ${GAITLAB_ARM_SYSROOT})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# The header-only packages' CMake configs, named explicitly (find_package uses <Pkg>_DIR as given, so
# the root-path restriction above cannot hide them). Boost is for its headers only: a compiled Boost
# component found this way would be the x86-64 library and fail to link.
set(nlohmann_json_DIR /usr/share/cmake/nlohmann_json CACHE PATH "nlohmann-json (header-only, host copy)")
set(Catch2_DIR /usr/lib/cmake/Catch2 CACHE PATH "Catch2 2.13 (header-only, host copy)")
set(Eigen3_DIR /usr/share/eigen3/cmake CACHE PATH "Eigen 3.4 (header-only, host copy)")
set(CLI11_DIR /usr/share/cmake/CLI11 CACHE PATH "CLI11 (header-only, host copy)")
set(Boost_DIR /usr/lib/x86_64-linux-gnu/cmake/Boost-1.74.0 CACHE PATH "Boost (headers only, host copy)")
set(boost_headers_DIR /usr/lib/x86_64-linux-gnu/cmake/boost_headers-1.74.0 CACHE PATH "Boost::headers")
set(Boost_INCLUDE_DIR /usr/include CACHE PATH "Boost headers")

# ctest and Catch2's test discovery run the ARM test binaries through qemu-arm with the ARM sysroot.
set(CMAKE_CROSSCOMPILING_EMULATOR "qemu-arm;-L;${GAITLAB_ARM_SYSROOT}")
