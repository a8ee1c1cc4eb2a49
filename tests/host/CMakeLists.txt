gaitlab_add_test(test_host LABEL unit
  SOURCES test_mega_balance.cpp test_run_dir.cpp
  LIBS gaitlab_env gaitlab_run gaitlab_learn)
