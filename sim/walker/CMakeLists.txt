# sim/walker: the planar ODE model of Gymnasium's BipedalWalker-v3 (normal terrain), task walker-ode.
add_library(gaitlab_sim_walker STATIC walker_model.cpp)
target_include_directories(gaitlab_sim_walker PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gaitlab_sim_walker PUBLIC PkgConfig::ODE)
