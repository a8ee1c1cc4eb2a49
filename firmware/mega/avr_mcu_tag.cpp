// simavr's ".mmcu" section (format of simavr/avr/avr_mcu_section.h, declared here because that header
// is not on avr-gcc's include path): the ELF names its MCU and clock, so `simavr gaitlab-mega.elf`
// needs no -m/-f. The section lives outside flash (linked at 0x910000) and is stripped from the hex.
#include <stdint.h>

#ifndef GAITLAB_MCU_NAME
#error "GAITLAB_MCU_NAME (the board's MCU, from board.cmake) must be defined"
#endif

namespace {

// simavr's tag numbers: AVR_MMCU_TAG (end) = 0, AVR_MMCU_TAG_NAME = 1, AVR_MMCU_TAG_FREQUENCY = 2.
struct __attribute__((packed)) MmcuTags {
  uint8_t name_tag;
  uint8_t name_len;
  char name[64];  // simavr's parser expects the fixed 64-byte string of avr_mmcu_string_t
  uint8_t frequency_tag;
  uint8_t frequency_len;
  uint32_t frequency_hz;
  uint8_t end_tag;
  uint8_t end_len;
};

}  // namespace

// One struct keeps the tags in order; `_mmcu` is the symbol the linker is told to keep.
extern "C" const MmcuTags _mmcu __attribute__((used, section(".mmcu"))) = {
    1, 64, GAITLAB_MCU_NAME, 2, 4, F_CPU, 0, 0,
};
