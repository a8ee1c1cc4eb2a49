# hostd's CLI and its wiring: robot connections (port, emulator over a pty, emulator in-process),
# run configuration, subcommands.
add_library(gaitlab_app STATIC commands.cpp connect.cpp emulator_process.cpp inprocess_transport.cpp
  train_config.cpp tasks.cpp compare.cpp brat_backends.cpp)
target_link_libraries(gaitlab_app PUBLIC gaitlab_link gaitlab_learn gaitlab_env gaitlab_run gaitlab_emu
  nlohmann_json::nlohmann_json)
target_include_directories(gaitlab_app PUBLIC ${PROJECT_SOURCE_DIR})

add_executable(hostd main.cpp)
target_link_libraries(hostd PRIVATE gaitlab_app CLI11::CLI11)
