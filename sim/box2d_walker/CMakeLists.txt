# sim/box2d_walker: Gymnasium's BipedalWalker-v3 (normal terrain) ported to Box2D 2.4 (Debian's
# libbox2d-dev), with numpy's PCG64 stream so a seed gives the reference's terrain and push.
add_library(gaitlab_sim_box2d_walker STATIC box2d_walker_model.cpp numpy_random.cpp)
target_include_directories(gaitlab_sim_box2d_walker PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gaitlab_sim_box2d_walker PRIVATE box2d::box2d)
