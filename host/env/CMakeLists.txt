# Tasks: robot + reward/observation/termination, behind the Gym-style Env interface.
add_library(gaitlab_env STATIC mega_balance.cpp)
target_link_libraries(gaitlab_env PUBLIC gaitlab_common nlohmann_json::nlohmann_json)
target_include_directories(gaitlab_env PUBLIC ${PROJECT_SOURCE_DIR})
