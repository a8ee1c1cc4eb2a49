# Cross toolchain for AVR boards with Debian's gcc-avr (5.4) and avr-libc.
# The MCU and clock come from the board file named by GAITLAB_BOARD (firmware/<board>/board.cmake).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR avr)

if(NOT GAITLAB_BOARD)
  set(GAITLAB_BOARD mega2560)
endif()
set(_gaitlab_board_file "${CMAKE_CURRENT_LIST_DIR}/../firmware/mega/board.cmake")
if(NOT GAITLAB_BOARD STREQUAL "mega2560")
  message(FATAL_ERROR "GAITLAB_BOARD='${GAITLAB_BOARD}' is unknown; known boards: mega2560")
endif()
include(${_gaitlab_board_file})

find_program(CMAKE_C_COMPILER avr-gcc REQUIRED)
find_program(CMAKE_CXX_COMPILER avr-g++ REQUIRED)
find_program(AVR_SIZE avr-size REQUIRED)
find_program(AVR_OBJCOPY avr-objcopy REQUIRED)

set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
set(_avr_flags "-mmcu=${GAITLAB_MCU} -DF_CPU=${GAITLAB_F_CPU} -ffunction-sections -fdata-sections")
set(CMAKE_C_FLAGS_INIT "${_avr_flags}")
set(CMAKE_CXX_FLAGS_INIT "${_avr_flags} -std=gnu++14 -fno-exceptions -fno-rtti -fno-threadsafe-statics")
set(CMAKE_EXE_LINKER_FLAGS_INIT "-mmcu=${GAITLAB_MCU} -Wl,--gc-sections")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
