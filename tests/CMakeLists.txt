# One test executable per library (tests/<lib>/*.cpp), one test file per source file.
# Libraries without torch register each test case with ctest; torch-linked ones one entry
# per suite, because every libtorch process pays ~0.5 s to start.
include(GoogleTest)

set(FT_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data")
find_package(nlohmann_json 3 REQUIRED)  # the browser tests read check_page.py's JSON report

function(ft_add_test_suite lib)
  cmake_parse_arguments(ARG "WHOLE" "" "DEPS" ${ARGN})
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${lib}/*.cpp)
  if(NOT _srcs)
    return()
  endif()
  add_executable(test_${lib} ${_srcs})
  target_link_libraries(test_${lib} PRIVATE ${ARG_DEPS} ft_test_support GTest::gtest_main)
  if(ARG_WHOLE)
    # One ctest entry per GoogleTest suite (not per case: each libtorch process pays ~0.5 s
    # to start), so `ctest -j` spreads them. The suites are read from the sources; a last
    # entry runs whatever no suite filter matched, so a case the parser missed still runs.
    set(_suites "")
    foreach(_src ${_srcs})
      file(STRINGS ${_src} _lines REGEX "^(TEST|TEST_F|TEST_P|TYPED_TEST)\\(")
      foreach(_line ${_lines})
        string(REGEX REPLACE "^[A-Z_]+\\( *([A-Za-z0-9_]+).*" "\\1" _suite "${_line}")
        list(APPEND _suites ${_suite})
      endforeach()
    endforeach()
    list(REMOVE_DUPLICATES _suites)
    list(SORT _suites)
    set(_covered "")
    foreach(_suite ${_suites})
      add_test(NAME ${lib}.${_suite} COMMAND test_${lib} "--gtest_filter=${_suite}.*:*/${_suite}.*")
      set_tests_properties(${lib}.${_suite} PROPERTIES TIMEOUT 900 LABELS ${lib})
      string(APPEND _covered "${_suite}.*:*/${_suite}.*:")
    endforeach()
    add_test(NAME ${lib}.rest COMMAND test_${lib} "--gtest_filter=-${_covered}")
    set_tests_properties(${lib}.rest PROPERTIES TIMEOUT 900 LABELS ${lib})
  else()
    gtest_discover_tests(test_${lib} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  endif()
endfunction()

add_library(ft_test_support INTERFACE)
target_include_directories(ft_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(ft_test_support INTERFACE
  FT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  FT_SHARED_DATA_DIR="${FT_SHARED_DATA_DIR}"
  FT_CLI_PATH="$<TARGET_FILE:fingertrack>"
  FT_PYTHON="/usr/bin/python3")
target_link_libraries(ft_test_support INTERFACE GTest::gtest)

ft_add_test_suite(core DEPS fingertrack::core tomlplusplus::tomlplusplus)
ft_add_test_suite(hand DEPS fingertrack::hand)
ft_add_test_suite(io DEPS fingertrack::io)
ft_add_test_suite(sim DEPS fingertrack::sim)
ft_add_test_suite(analysis DEPS fingertrack::analysis)
ft_add_test_suite(fusion DEPS fingertrack::fusion fingertrack::sim)
ft_add_test_suite(occlusion DEPS fingertrack::occlusion)
ft_add_test_suite(dataset DEPS fingertrack::dataset)
# The viewer: scenes, the page, and the page in headless Chromium (skipped without chromium).
ft_add_test_suite(view DEPS fingertrack::view nlohmann_json::nlohmann_json)
# Each suite links the libraries its tests include, nothing more (the runtime suite makes
# its models with random_nets.h and zip_test_writer.h, not with learn).
ft_add_test_suite(learn WHOLE DEPS fingertrack::learn fingertrack::runtime_script "${TORCH_LIBRARIES}")
# `track`'s replay (torch-free: each case its own ctest entry).
ft_add_test_suite(replay DEPS fingertrack::replay)
ft_add_test_suite(eval WHOLE DEPS fingertrack::eval fingertrack::runtime_script "${TORCH_LIBRARIES}")
ft_add_test_suite(runtime WHOLE DEPS fingertrack::runtime_script "${TORCH_LIBRARIES}")
# Live streaming: the wire formats, the listener in-process, and stream -> track --listen ->
# a Python (pyliblo) receiver over loopback.
# WHOLE: one entry per suite, so a fixture exports its model and replays its sessions once.
ft_add_test_suite(stream WHOLE DEPS fingertrack::stream)
if(TARGET test_stream)
  add_dependencies(test_stream fingertrack)
endif()
# Runs the fingertrack command line: exit codes and one-line messages for bad input.
ft_add_test_suite(cli DEPS fingertrack::io nlohmann_json::nlohmann_json)
if(TARGET test_cli)
  add_dependencies(test_cli fingertrack)
endif()

# Damaged session files: `inspect` on 60 randomly damaged copies of simulated sessions
# must neither crash nor hang (scripts/damaged_files.sh; the report runs 1000).
add_executable(damaged_files ${CMAKE_CURRENT_SOURCE_DIR}/tools/damaged_files.cpp)
target_link_libraries(damaged_files PRIVATE fingertrack::io ft_test_support CLI11::CLI11)
add_test(NAME damaged_files
         COMMAND ${CMAKE_SOURCE_DIR}/scripts/damaged_files.sh ${CMAKE_BINARY_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/damaged_files_corpus 60)
set_tests_properties(damaged_files PROPERTIES TIMEOUT 900)
# `cmake --install` into a temporary prefix gives a toolkit that finds its data files.
add_test(NAME install COMMAND ${CMAKE_SOURCE_DIR}/scripts/install_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(install PROPERTIES TIMEOUT 600)
