# Run directories (config, log, checkpoints, policy, curve) and the TrainContext learners run in.
add_library(gaitlab_run STATIC run_dir.cpp run_context.cpp)
target_link_libraries(gaitlab_run PUBLIC gaitlab_config nlohmann_json::nlohmann_json)
target_include_directories(gaitlab_run PUBLIC ${PROJECT_SOURCE_DIR})
