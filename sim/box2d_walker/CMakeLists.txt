# sim/box2d_walker: Gymnasium's BipedalWalker-v3 (normal terrain) on Box2D 2.3's algorithms (b23/,
# our own, for this scene) or on Debian's libbox2d 2.4.1, with numpy's PCG64 stream so a seed
# gives the reference's terrain and push.
add_library(gaitlab_sim_box2d_walker STATIC
  box2d_walker_model.cpp numpy_random.cpp b23_walker_physics.cpp libbox2d_walker_physics.cpp
  b23/collision.cpp b23/island_solver.cpp b23/island_velocity.cpp b23/toi.cpp b23/world.cpp b23/world_toi.cpp)
target_include_directories(gaitlab_sim_box2d_walker PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gaitlab_sim_box2d_walker PRIVATE box2d::box2d)
