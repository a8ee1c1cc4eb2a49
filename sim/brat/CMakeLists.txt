# The BRAT ODE model (docs/brat.md): torso, two three-joint legs of HS-645 servos, a ground plane.
add_library(gaitlab_sim_brat STATIC brat_model.cpp)
target_include_directories(gaitlab_sim_brat PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gaitlab_sim_brat PUBLIC PkgConfig::ODE Threads::Threads)
