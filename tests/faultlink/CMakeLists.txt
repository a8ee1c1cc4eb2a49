# tests/faultlink: the fault model on a fake clock (unit), and gaitlab-faultlink between hostd and
# gaitlab-emu over real ptys (integration).
gaitlab_add_test(test_fault_injector LABEL unit SOURCES test_fault_injector.cpp LIBS gaitlab_faultlink_model)

gaitlab_add_test(test_faultlink LABEL integration
  SOURCES test_faultlink.cpp
  LIBS nlohmann_json::nlohmann_json Threads::Threads)
target_include_directories(test_faultlink PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(test_faultlink hostd gaitlab-emu gaitlab-faultlink)
