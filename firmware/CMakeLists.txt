add_subdirectory(core)
# The Mega board: the firmware ELF in the AVR build, its driver logic as a host library otherwise.
add_subdirectory(mega)

if(GAITLAB_AVR)
  # Print what the freestanding libraries cost on the ATmega2560 (flash = text + data, RAM = data + bss).
  add_custom_target(avr-size ALL
    COMMAND ${AVR_SIZE} --totals $<TARGET_FILE:gaitlab_common> $<TARGET_FILE:gaitlab_node>
    DEPENDS gaitlab_common gaitlab_node
    COMMENT "avr-size of the protocol and node core for ${GAITLAB_MCU}"
    VERBATIM)
endif()
