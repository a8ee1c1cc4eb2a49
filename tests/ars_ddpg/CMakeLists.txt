# tests/ars_ddpg: ARS, DDPG and the pieces they added (running normaliser, Mlp input gradient,
# continuous replay), on small continuous fake envs.
gaitlab_add_test(test_ars_ddpg LABEL unit
  SOURCES test_ars_ddpg.cpp
  LIBS gaitlab_learn)
