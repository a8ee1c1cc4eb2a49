# sim/faultlink: a fault-injecting link (the model, a pure library tested on a fake clock) and the
# relay program gaitlab-faultlink that puts it between a node and hostd.
add_library(gaitlab_faultlink_model STATIC fault_schedule.cpp fault_injector.cpp)
target_include_directories(gaitlab_faultlink_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gaitlab_faultlink_model PUBLIC gaitlab_common)

add_library(gaitlab_faultlink STATIC relay.cpp frame_tap.cpp bench.cpp)
target_link_libraries(gaitlab_faultlink PUBLIC gaitlab_faultlink_model gaitlab_pty nlohmann_json::nlohmann_json
  Threads::Threads)

add_executable(gaitlab-faultlink main.cpp)
target_link_libraries(gaitlab-faultlink PRIVATE gaitlab_faultlink CLI11::CLI11)
