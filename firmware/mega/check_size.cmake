# cmake -DAVR_SIZE=avr-size -DAVR_OBJCOPY=avr-objcopy -DELF=file.elf -DFLASH_BUDGET=bytes
#       -DRAM_BUDGET=bytes -P check_size.cmake
# Prints flash (text + data) and static RAM (data + bss) of the ELF and fails past either budget,
# or when a schema line of common/messages.hpp made it into the image.
execute_process(COMMAND ${AVR_SIZE} -A ${ELF} OUTPUT_VARIABLE _out RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "avr-size failed on ${ELF}")
endif()
foreach(_section text data bss)
  set(_${_section} 0)
  if(_out MATCHES "\n\\.${_section}[ \t]+([0-9]+)")
    set(_${_section} ${CMAKE_MATCH_1})
  endif()
endforeach()
math(EXPR _flash "${_text} + ${_data}")
math(EXPR _ram "${_data} + ${_bss}")
math(EXPR _flash_pct "100 * ${_flash} / ${FLASH_BUDGET}")
math(EXPR _ram_pct "100 * ${_ram} / ${RAM_BUDGET}")
message(STATUS "gaitlab-mega: flash ${_flash} / ${FLASH_BUDGET} bytes (${_flash_pct} %), "
               "static RAM ${_ram} / ${RAM_BUDGET} bytes (${_ram_pct} %) "
               "[text ${_text}, data ${_data}, bss ${_bss}]")
if(_flash GREATER FLASH_BUDGET)
  message(FATAL_ERROR "flash ${_flash} bytes exceeds the budget of ${FLASH_BUDGET}")
endif()
if(_ram GREATER RAM_BUDGET)
  message(FATAL_ERROR "static RAM ${_ram} bytes exceeds the budget of ${RAM_BUDGET}")
endif()

# The schema lines exist for the compiler (schema hash, CRC seeds). One in the image means something
# calls crc_seed()/fnv1a() at run time: a hash per frame and ~960 bytes of SRAM (string literals live
# in .data on the AVR), the cost kCrcSeeds removed.
set(_image ${ELF}.schema-check.bin)
execute_process(COMMAND ${AVR_OBJCOPY} -O binary -j .text -j .data ${ELF} ${_image}
                RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "avr-objcopy failed on ${ELF}")
endif()
file(STRINGS ${_image} _schema_lines REGEX "u8:protocol_version|u8:ref_seq|u8:key")
file(REMOVE ${_image})
if(_schema_lines)
  message(FATAL_ERROR "schema text in the firmware image (a run-time crc_seed()?): ${_schema_lines}")
endif()
