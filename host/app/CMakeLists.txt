# hostd's CLI and its wiring: robot connections (port, emulator over a pty, emulator in-process),
# run configuration, subcommands.
# With GAITLAB_HOSTD_EMULATOR (host/CMakeLists.txt) the emulator-backed sources; without it (the Pi
# build) emulator_absent.cpp, which answers every request for the emulator with a clear error.
if(GAITLAB_HOSTD_EMULATOR)
  set(_gaitlab_app_emulator_sources tasks.cpp inprocess_transport.cpp emulator_wired.cpp hubo_learning.cpp hubo_runs.cpp)
  set(_gaitlab_app_emulator_libs gaitlab_emu gaitlab_sim_humanoid)
else()
  set(_gaitlab_app_emulator_sources emulator_absent.cpp)
  set(_gaitlab_app_emulator_libs)
endif()
add_library(gaitlab_app STATIC backend.cpp commands.cpp connect.cpp emulator_process.cpp train_config.cpp compare.cpp
  compare_plot.cpp hubo_figures.cpp
  brat_backends.cpp ${_gaitlab_app_emulator_sources})
# gaitlab_secret_file: brat-node's reader of the shared secret file, so both sides read it alike.
target_link_libraries(gaitlab_app PUBLIC gaitlab_config gaitlab_link gaitlab_learn gaitlab_env gaitlab_run
  gaitlab_secret_file ${_gaitlab_app_emulator_libs} nlohmann_json::nlohmann_json)
target_include_directories(gaitlab_app PUBLIC ${PROJECT_SOURCE_DIR})

add_executable(hostd main.cpp)
target_link_libraries(hostd PRIVATE gaitlab_app CLI11::CLI11)
