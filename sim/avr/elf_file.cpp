#include "sim/avr/elf_file.hpp"

#include <elf.h>
#include <fcntl.h>
#include <gelf.h>
#include <libelf.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cxxabi.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <stdexcept>

namespace gaitlab::sim {
namespace {

[[noreturn]] void refuse(const std::string& path, const std::string& why) {
  throw std::runtime_error("firmware '" + path + "' " + why);
}

// Opens `path` with libelf and hands the handle and the file size to `use`; closes both whatever `use` does.
void with_elf(const std::string& path, const std::function<void(Elf*, uint64_t file_size)>& use) {
  if (elf_version(EV_CURRENT) == EV_NONE) throw std::runtime_error("libelf is too old");
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) refuse(path, std::string("cannot be read: ") + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) refuse(path, "is a directory, not an ELF file");
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) refuse(path, std::string("cannot be read: ") + std::strerror(errno));
  Elf* elf = elf_begin(fd, ELF_C_READ, nullptr);
  struct Closer {
    int fd;
    Elf* elf;
    ~Closer() {
      if (elf != nullptr) elf_end(elf);
      ::close(fd);
    }
  } closer{fd, elf};
  if (elf == nullptr || elf_kind(elf) != ELF_K_ELF) refuse(path, "is not an ELF file (build-mega/firmware/mega/gaitlab-mega.elf is)");
  use(elf, static_cast<uint64_t>(st.st_size));
}

}  // namespace

void check_avr_elf(const std::string& path) {
  with_elf(path, [&](Elf* elf, uint64_t file_size) {
    GElf_Ehdr eh;
    if (gelf_getehdr(elf, &eh) == nullptr) refuse(path, "has a truncated ELF header");
    if (eh.e_ident[EI_CLASS] != ELFCLASS32 || eh.e_machine != EM_AVR) {
      refuse(path, "is an ELF for machine " + std::to_string(eh.e_machine) + " (" +
                       (eh.e_ident[EI_CLASS] == ELFCLASS64 ? "64" : "32") + "-bit), not an AVR one (machine " +
                       std::to_string(EM_AVR) + ")");
    }
    const uint64_t headers_end = eh.e_shoff + static_cast<uint64_t>(eh.e_shnum) * eh.e_shentsize;
    if (eh.e_shoff == 0 || headers_end > file_size) {
      refuse(path, "is truncated: its section headers end at byte " + std::to_string(headers_end) + " of " +
                       std::to_string(file_size));
    }
    size_t shstrndx = 0;
    if (elf_getshdrstrndx(elf, &shstrndx) != 0) refuse(path, "is truncated or damaged: " + std::string(elf_errmsg(-1)));
    bool has_text = false;
    for (Elf_Scn* scn = elf_nextscn(elf, nullptr); scn != nullptr; scn = elf_nextscn(elf, scn)) {
      GElf_Shdr sh;
      if (gelf_getshdr(scn, &sh) == nullptr) refuse(path, "has a damaged section header");
      if (sh.sh_type == SHT_NOBITS || sh.sh_size == 0) continue;
      // libelf refuses the data of a section that runs past the end of the file.
      Elf_Data* data = elf_getdata(scn, nullptr);
      const char* name = elf_strptr(elf, shstrndx, sh.sh_name);
      if (data == nullptr) refuse(path, "is truncated: section " + std::string(name ? name : "?") + " is not all there");
      if (name != nullptr && std::strcmp(name, ".text") == 0) has_text = true;
    }
    if (!has_text) refuse(path, "has no program (no .text section)");
  });
}

namespace {

// Every symbol of the ELF's symbol tables with its name, until `use` returns false.
void for_each_symbol(const std::string& path, const std::function<bool(const char*, const GElf_Sym&)>& use) {
  with_elf(path, [&](Elf* elf, uint64_t) {
    for (Elf_Scn* scn = elf_nextscn(elf, nullptr); scn != nullptr; scn = elf_nextscn(elf, scn)) {
      GElf_Shdr sh;
      if (gelf_getshdr(scn, &sh) == nullptr || sh.sh_type != SHT_SYMTAB || sh.sh_entsize == 0) continue;
      Elf_Data* data = elf_getdata(scn, nullptr);
      if (data == nullptr) continue;
      for (size_t i = 0; i < sh.sh_size / sh.sh_entsize; ++i) {
        GElf_Sym sym;
        if (gelf_getsym(data, static_cast<int>(i), &sym) == nullptr) continue;
        const char* s = elf_strptr(elf, sh.sh_link, sym.st_name);
        if (s != nullptr && !use(s, sym)) return;
      }
    }
  });
}

}  // namespace

std::optional<uint32_t> elf_symbol_address(const std::string& path, const std::string& name) {
  std::optional<uint32_t> found;
  for_each_symbol(path, [&](const char* s, const GElf_Sym& sym) {
    if (name == s) found = static_cast<uint32_t>(sym.st_value);
    return !found;
  });
  return found;
}

std::vector<ElfFunction> elf_functions(const std::string& path) {
  std::vector<ElfFunction> out;
  for_each_symbol(path, [&](const char* s, const GElf_Sym& sym) {
    const int type = GELF_ST_TYPE(sym.st_info);
    if ((type == STT_FUNC || type == STT_NOTYPE) && sym.st_size > 0) {
      int status = 0;
      char* demangled = abi::__cxa_demangle(s, nullptr, nullptr, &status);
      out.push_back({status == 0 && demangled ? demangled : s, static_cast<uint32_t>(sym.st_value),
                     static_cast<uint32_t>(sym.st_size)});
      std::free(demangled);
    }
    return true;
  });
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.address < b.address; });
  return out;
}

}  // namespace gaitlab::sim
