# Hardware in the loop: hostd against gaitlab-avr-sim running the real Mega firmware ELF
# (build-mega/firmware/mega/gaitlab-mega.elf, built by `cmake --preset mega && cmake --build build-mega`),
# and the harness itself against tiny programs of known behaviour (fixtures/fixtures.S).
find_program(GAITLAB_AVR_GCC avr-gcc)
set(_fixture_dir ${CMAKE_CURRENT_BINARY_DIR}/fixtures)
set(_fixtures)
if(NOT GAITLAB_AVR_GCC)
  message(WARNING "no avr-gcc: the HIL tests that run the fixtures will fail (apt install gcc-avr avr-libc)")
  set(_fixture_list)
else()
  set(_fixture_list watchdog jump_to_0 run_off reader_fast reader_slow)
endif()
foreach(fixture ${_fixture_list})
  string(TOUPPER ${fixture} _define)
  add_custom_command(OUTPUT ${_fixture_dir}/${fixture}.elf
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_fixture_dir}
    COMMAND ${GAITLAB_AVR_GCC} -mmcu=atmega2560 -nostartfiles -DFIXTURE_${_define}
            -o ${_fixture_dir}/${fixture}.elf ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/fixtures.S
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/fixtures.S
    COMMENT "HIL fixture ${fixture}.elf"
    VERBATIM)
  list(APPEND _fixtures ${_fixture_dir}/${fixture}.elf)
endforeach()
add_custom_target(hil_fixtures DEPENDS ${_fixtures})

gaitlab_add_test(test_hil LABEL hil
  SOURCES test_hil.cpp test_hil_rig.cpp test_hil_flood.cpp
  LIBS gaitlab_avr_sim gaitlab_common nlohmann_json::nlohmann_json Threads::Threads)
target_include_directories(test_hil PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_hil PRIVATE GAITLAB_HIL_FIXTURE_DIR="${_fixture_dir}")
add_dependencies(test_hil hostd gaitlab-avr-sim hil_fixtures)
