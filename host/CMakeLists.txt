# hostd: configuration sections (config/), transports and sessions (link/), learners (learn/), robot + task environments (env/),
# run directories (run/), and the CLI (app/).
# OFF: hostd without the simulator (no ODE): the walker task, the in-process emulator, compare and
# the walker benchmarks answer with an error (host/app/emulator_absent.cpp). The Pi build forces it
# OFF (top CMakeLists.txt); the native tree needs it ON (its simulator tests use the walker task).
option(GAITLAB_HOSTD_EMULATOR "hostd: wire in the ODE emulator (in-process emulator, walker, compare)" ON)
message(STATUS "gaitlab: hostd with the emulator: ${GAITLAB_HOSTD_EMULATOR}")
add_subdirectory(config)
add_subdirectory(link)
add_subdirectory(learn)
add_subdirectory(env)
add_subdirectory(run)
add_subdirectory(app)
