# tests/neat: the NEAT operators on hand-made genomes, the networks, XOR, determinism, checkpoints.
gaitlab_add_test(test_neat LABEL unit
  SOURCES test_neat.cpp
  LIBS gaitlab_learn)
