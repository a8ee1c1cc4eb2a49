# The BRAT ODE model (sim/brat): standing, servo speed and torque limits, falls, stops, determinism.
gaitlab_add_test(test_brat_sim LABEL unit SOURCES test_brat_model.cpp LIBS gaitlab_sim_brat)
