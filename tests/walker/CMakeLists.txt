# tests/walker: the planar walker model (sim/walker) and the `walker` task (host/env/walker_task).
gaitlab_add_test(test_walker LABEL unit SOURCES test_walker.cpp LIBS gaitlab_env gaitlab_learn gaitlab_sim_walker Threads::Threads)
