# Arduino Mega 2560 board: portable driver logic (ring buffers, USART buffers, TWI state machine,
# ADXL345, stepper bank, LEDs) built for the AVR and, as gaitlab_mega_logic, for the host tests;
# the avr_*.cpp files are the only ones that touch real registers and exist only in the AVR build.
set(GAITLAB_MEGA_LOGIC_SOURCES twi_master.cpp adxl345.cpp stepper_bank.cpp)

if(GAITLAB_AVR)
  add_executable(gaitlab-mega.elf ${GAITLAB_MEGA_LOGIC_SOURCES} avr_board.cpp avr_main.cpp
    avr_mcu_tag.cpp)
  target_link_libraries(gaitlab-mega.elf PRIVATE gaitlab_node gaitlab_common)
  set_target_properties(gaitlab-mega.elf PROPERTIES
    CXX_STANDARD ${GAITLAB_FREESTANDING_STD} CXX_EXTENSIONS ON
    RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  target_compile_options(gaitlab-mega.elf PRIVATE -Os -fno-exceptions -fno-rtti)
  target_compile_definitions(gaitlab-mega.elf PRIVATE GAITLAB_MCU_NAME="${GAITLAB_MCU}")
  # Keep simavr's .mmcu tags (avr_mcu_tag.cpp) through --gc-sections, outside the flash image.
  target_link_options(gaitlab-mega.elf PRIVATE -Wl,--undefined=_mmcu -Wl,--section-start=.mmcu=0x910000)
  set(_elf ${CMAKE_CURRENT_BINARY_DIR}/gaitlab-mega.elf)
  set(_hex ${CMAKE_CURRENT_BINARY_DIR}/gaitlab-mega.hex)
  # The hex is what avrdude flashes; the size check fails the build past the budget (issue 3).
  add_custom_command(TARGET gaitlab-mega.elf POST_BUILD
    COMMAND ${AVR_OBJCOPY} -O ihex -R .eeprom -R .mmcu ${_elf} ${_hex}
    COMMAND ${CMAKE_COMMAND} -DAVR_SIZE=${AVR_SIZE} -DAVR_OBJCOPY=${AVR_OBJCOPY} -DELF=${_elf}
            -DFLASH_BUDGET=32768
            -DRAM_BUDGET=4096 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_size.cmake
    BYPRODUCTS ${_hex}
    COMMENT "gaitlab-mega.hex and the flash/RAM budget check"
    VERBATIM)
else()
  add_library(gaitlab_mega_logic STATIC ${GAITLAB_MEGA_LOGIC_SOURCES})
  target_link_libraries(gaitlab_mega_logic PUBLIC gaitlab_common)
  target_include_directories(gaitlab_mega_logic PUBLIC ${PROJECT_SOURCE_DIR})
  set_target_properties(gaitlab_mega_logic PROPERTIES
    CXX_STANDARD ${GAITLAB_FREESTANDING_STD} CXX_EXTENSIONS ON)
  target_compile_options(gaitlab_mega_logic PRIVATE -fno-exceptions -fno-rtti)
endif()
