# Hardware in the loop: hostd against gaitlab-avr-sim running the real Mega firmware ELF
# (build-mega/firmware/mega/gaitlab-mega.elf, built by `cmake --preset mega && cmake --build build-mega`).
gaitlab_add_test(test_hil LABEL hil
  SOURCES test_hil.cpp
  LIBS gaitlab_avr_sim gaitlab_common nlohmann_json::nlohmann_json Threads::Threads)
target_include_directories(test_hil PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(test_hil hostd gaitlab-avr-sim)
