# libFuzzer targets (preset `fuzz`, GAITLAB_FUZZ in the top CMakeLists.txt; run by tools/fuzz). Each
# links the library it attacks, built with coverage, ASan and UBSan; corpus/<target>/ holds its seeds.
function(gaitlab_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endfunction()

gaitlab_add_fuzzer(fuzz_frame_receiver SOURCES fuzz_frame_receiver.cpp LIBS gaitlab_common)
gaitlab_add_fuzzer(fuzz_messages SOURCES fuzz_messages.cpp LIBS gaitlab_common)
gaitlab_add_fuzzer(fuzz_node SOURCES fuzz_node.cpp LIBS gaitlab_node)
gaitlab_add_fuzzer(fuzz_ssc32_reply SOURCES fuzz_ssc32_reply.cpp LIBS gaitlab_pi)
# train_config.cpp is the only hostd source the reader needs: linking gaitlab_app would build the
# links, the run store and every command.
gaitlab_add_fuzzer(fuzz_config SOURCES fuzz_config.cpp ${PROJECT_SOURCE_DIR}/host/app/train_config.cpp
  LIBS gaitlab_learn gaitlab_env)
