#pragma once
// The few ELF header fields that say which machine a program is for (System V gABI, "ELF Header":
// e_ident[EI_CLASS] at 4, e_ident[EI_DATA] at 5, e_machine a 16-bit field at 18 in the file's byte
// order). Read by hand so the check needs neither `file` nor <elf.h>'s host-only assumptions.
#include <array>
#include <cstdint>
#include <fstream>
#include <optional>
#include <string>

namespace gaitlab::test {

inline constexpr std::uint16_t kElfMachineArm = 40;     // EM_ARM
inline constexpr std::uint16_t kElfMachineX86_64 = 62;  // EM_X86_64
inline constexpr int kElfClass32 = 1;                   // ELFCLASS32
inline constexpr int kElfDataLittle = 1;                // ELFDATA2LSB

struct ElfHeader {
  int elf_class = 0;  // 1 = 32-bit, 2 = 64-bit
  int data = 0;       // 1 = little-endian, 2 = big-endian
  std::uint16_t machine = 0;
};

// nullopt when the file cannot be read or does not start with the ELF magic.
inline std::optional<ElfHeader> read_elf_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<unsigned char, 20> b{};
  if (!in.read(reinterpret_cast<char*>(b.data()), b.size())) return std::nullopt;
  if (b[0] != 0x7F || b[1] != 'E' || b[2] != 'L' || b[3] != 'F') return std::nullopt;
  ElfHeader h;
  h.elf_class = b[4];
  h.data = b[5];
  h.machine = h.data == 2 ? static_cast<std::uint16_t>(b[18] << 8 | b[19])
                          : static_cast<std::uint16_t>(b[19] << 8 | b[18]);
  return h;
}

}  // namespace gaitlab::test
