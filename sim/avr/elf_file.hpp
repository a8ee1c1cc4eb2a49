#pragma once
// What gaitlab-avr-sim needs to know about a firmware file before simavr's loader sees it: simavr
// 1.6 segfaults on a 64-bit ELF, prints "<file>: Success" for a text file and runs an AVR ELF with
// no program from address 0 until it crashes.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace gaitlab::sim {

// Throws std::runtime_error naming `path` and what is wrong with it unless it is a readable
// 32-bit little-endian AVR ELF whose sections are all in the file and that has a non-empty .text.
void check_avr_elf(const std::string& path);

// The flash byte address of a symbol (a function's entry), if the ELF has a symbol table with it.
std::optional<uint32_t> elf_symbol_address(const std::string& path, const std::string& name);

struct ElfFunction {
  std::string name;  // demangled
  uint32_t address;  // flash byte address
  uint32_t size;     // bytes
};
// The ELF's functions (STT_FUNC symbols with a size, and sized STT_NOTYPE ones: libgcc's), by address.
std::vector<ElfFunction> elf_functions(const std::string& path);

}  // namespace gaitlab::sim
