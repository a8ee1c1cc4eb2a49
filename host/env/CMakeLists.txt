# Tasks: robot + reward/observation/termination, behind the Gym-style Env interface. The walker tasks
# (Box2D and ODE walkers) only in a build with the emulator (GAITLAB_HOSTD_EMULATOR, host/CMakeLists.txt).
add_library(gaitlab_env STATIC mega_balance.cpp discretised_env.cpp brat_walk.cpp hubo_task_config.cpp)
target_link_libraries(gaitlab_env PUBLIC gaitlab_common gaitlab_config nlohmann_json::nlohmann_json Threads::Threads)
if(GAITLAB_HOSTD_EMULATOR)
  target_sources(gaitlab_env PRIVATE walker_task.cpp hubo_task.cpp)
  target_link_libraries(gaitlab_env PUBLIC gaitlab_sim_walker gaitlab_sim_box2d_walker gaitlab_sim_humanoid)
endif()
target_include_directories(gaitlab_env PUBLIC ${PROJECT_SOURCE_DIR})
