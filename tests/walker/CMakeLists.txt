# tests/walker: the planar ODE walker model (sim/walker) and its task `walker-ode` (host/env/walker_task).
gaitlab_add_test(test_walker LABEL unit SOURCES test_walker.cpp LIBS gaitlab_env gaitlab_learn gaitlab_sim_walker Threads::Threads)
