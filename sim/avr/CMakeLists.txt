# sim/avr: hardware in the loop. The real Mega firmware ELF on simavr's ATmega2560, its pins, UART
# and TWI wired to the ODE Mega model (library gaitlab_avr_sim) and to a pty (gaitlab-avr-sim).
pkg_check_modules(SIMAVR REQUIRED IMPORTED_TARGET simavr)
find_library(GAITLAB_LIBELF elf REQUIRED)

add_library(gaitlab_avr_sim STATIC avr_board.cpp avr_board_observers.cpp elf_file.cpp firmware_cycles.cpp uart_line.cpp)
target_include_directories(gaitlab_avr_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gaitlab_avr_sim PUBLIC gaitlab_common gaitlab_sim_mega nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::SIMAVR ${GAITLAB_LIBELF})

add_executable(gaitlab-avr-sim main.cpp)
target_link_libraries(gaitlab-avr-sim PRIVATE gaitlab_avr_sim gaitlab_pty CLI11::CLI11)
