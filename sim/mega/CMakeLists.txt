# sim/mega: the ODE model of the seed-002 Mega biped, its 28BYJ-48 steppers and its ADXL345. The
# coil sequence comes from the firmware's pin map (firmware/mega/board_pins.hpp, a header only).
add_library(gaitlab_sim_mega STATIC mega_model.cpp stepper_28byj48.cpp adxl345_model.cpp push_schedule.cpp)
target_include_directories(gaitlab_sim_mega PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gaitlab_sim_mega PUBLIC PkgConfig::ODE)
