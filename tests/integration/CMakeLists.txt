# hostd and gaitlab-emu as separate processes over real pseudo-terminals.
gaitlab_add_test(test_hostd LABEL integration
  SOURCES test_hostd.cpp
  LIBS nlohmann_json::nlohmann_json Threads::Threads util)
target_include_directories(test_hostd PRIVATE ${PROJECT_SOURCE_DIR})
# The programs under test must be built first.
add_dependencies(test_hostd hostd gaitlab-emu)

# hostd's run directories when a run fails, is interrupted or resumed (locks, rollback, fsync).
gaitlab_add_test(test_hostd_durability LABEL integration
  SOURCES test_hostd_durability.cpp
  LIBS nlohmann_json::nlohmann_json Threads::Threads util)
target_include_directories(test_hostd_durability PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(test_hostd_durability hostd gaitlab-emu)

# brat-node against gaitlab-emu's emulated SSC-32 and MPU6050, hostd against brat-node over TCP.
gaitlab_add_test(test_brat_rig LABEL integration
  SOURCES test_brat_rig.cpp
  LIBS nlohmann_json::nlohmann_json Threads::Threads)
target_include_directories(test_brat_rig PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(test_brat_rig hostd gaitlab-emu brat-node)
