# Board facts for the Arduino Mega 2560 (ATmega2560 datasheet; SPEC.md §2). The AVR toolchain file
# reads MCU and F_CPU from here, so another board is another file, not an edit to the toolchain.
set(GAITLAB_MCU atmega2560)
set(GAITLAB_F_CPU 16000000UL)
