gaitlab_add_test(test_host LABEL unit
  SOURCES test_mega_balance.cpp test_run_dir.cpp test_durability.cpp test_checkpoint_sidecar.cpp test_evaluate.cpp
    test_brat_walk.cpp test_train_config.cpp test_config_fields.cpp test_run_context.cpp test_backend.cpp test_baselines.cpp test_walker_baselines.cpp
  LIBS gaitlab_env gaitlab_run gaitlab_learn gaitlab_app util)
gaitlab_add_test(test_hubo_figures LABEL unit SOURCES test_hubo_figures.cpp LIBS gaitlab_app)
