# Tasks: robot + reward/observation/termination, behind the Gym-style Env interface.
add_library(gaitlab_env STATIC mega_balance.cpp walker_task.cpp discretised_env.cpp brat_walk.cpp)
target_link_libraries(gaitlab_env PUBLIC gaitlab_common gaitlab_sim_walker nlohmann_json::nlohmann_json Threads::Threads)
target_include_directories(gaitlab_env PUBLIC ${PROJECT_SOURCE_DIR})
