# The runtime must not pull in Ceres (TOOLCHAIN.md, BLAS): it depends on core and hand only;
# torch stays PRIVATE (model files), the per-frame inference is plain Eigen.
find_package(nlohmann_json 3 REQUIRED)
ft_add_library(runtime DEPS fingertrack::hand
               PRIVATE_DEPS "${TORCH_LIBRARIES}" nlohmann_json::nlohmann_json)

# The C API: libfingertrack.so. Only the ft_* functions are exported; the static runtime and
# everything it pulls in stay hidden (no C++ symbol clashes with the host application).
add_library(fingertrack_c SHARED ${CMAKE_CURRENT_SOURCE_DIR}/capi/c_api.cpp)
target_link_libraries(fingertrack_c PRIVATE fingertrack::runtime "-Wl,--exclude-libs,ALL")
target_include_directories(fingertrack_c PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(fingertrack_c PRIVATE FT_BUILDING_C_API FT_VERSION="${PROJECT_VERSION}")
set_target_properties(fingertrack_c PROPERTIES
  OUTPUT_NAME fingertrack
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
add_library(fingertrack::c_api ALIAS fingertrack_c)

# The minimal C example: examples/track_session.c against libfingertrack.so only.
add_executable(track_session ${CMAKE_SOURCE_DIR}/examples/track_session.c)
target_link_libraries(track_session PRIVATE fingertrack_c m)
target_include_directories(track_session PRIVATE ${CMAKE_SOURCE_DIR}/examples)
set_target_properties(track_session PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# C test of the C API (compiled as C), and the C++ helper that writes its test data (a model
# converted from the reference .bin files and a CSV session). Both run under ctest; the helper
# is a fixture so the C test can run alone too.
if(FT_BUILD_TESTS)
  enable_testing()
  set(_rt_test_dir ${CMAKE_SOURCE_DIR}/tests/runtime)
  add_executable(test_runtime_c ${_rt_test_dir}/c_api_test.c)
  target_link_libraries(test_runtime_c PRIVATE fingertrack_c m)
  target_include_directories(test_runtime_c PRIVATE ${CMAKE_SOURCE_DIR}/examples)
  set_target_properties(test_runtime_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
  add_executable(ft_runtime_c_test_data ${_rt_test_dir}/support/make_c_test_data.cpp)
  target_link_libraries(ft_runtime_c_test_data PRIVATE fingertrack::runtime)
  target_include_directories(ft_runtime_c_test_data PRIVATE ${_rt_test_dir})
  target_compile_definitions(ft_runtime_c_test_data PRIVATE FT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  set(_rt_data ${CMAKE_CURRENT_BINARY_DIR}/c_test_data)
  add_test(NAME runtime_c_api_data
           COMMAND ft_runtime_c_test_data ${CMAKE_SOURCE_DIR}/../shared/data/pavllo2018 ${_rt_data})
  set_tests_properties(runtime_c_api_data PROPERTIES FIXTURES_SETUP runtime_c_data TIMEOUT 120)
  add_test(NAME runtime_c_api
           COMMAND test_runtime_c ${_rt_data}/reference.pt ${_rt_data}/session.csv
                   ${_rt_data}/markers_only.pt)
  set_tests_properties(runtime_c_api PROPERTIES FIXTURES_REQUIRED runtime_c_data TIMEOUT 120)
  # Garbage frames through the C API; scripts/fuzz_runtime.sh runs the same for 10^6 frames.
  add_executable(test_runtime_c_fuzz ${_rt_test_dir}/c_api_fuzz.c)
  target_link_libraries(test_runtime_c_fuzz PRIVATE fingertrack_c m)
  target_include_directories(test_runtime_c_fuzz PRIVATE ${CMAKE_SOURCE_DIR}/examples)
  set_target_properties(test_runtime_c_fuzz PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
    RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  add_test(NAME runtime_c_api_fuzz
           COMMAND test_runtime_c_fuzz ${_rt_data}/reference.pt ${_rt_data}/session.csv 100000 1)
  set_tests_properties(runtime_c_api_fuzz PROPERTIES FIXTURES_REQUIRED runtime_c_data TIMEOUT 300)
  add_test(NAME runtime_c_api_fuzz_gru
           COMMAND test_runtime_c_fuzz ${_rt_data}/gru.pt ${_rt_data}/session.csv 100000 2)
  set_tests_properties(runtime_c_api_fuzz_gru PROPERTIES FIXTURES_REQUIRED runtime_c_data TIMEOUT 300)
  add_test(NAME runtime_c_example
           COMMAND track_session ${_rt_data}/reference.pt ${_rt_data}/session.csv)
  set_tests_properties(runtime_c_example PROPERTIES FIXTURES_REQUIRED runtime_c_data TIMEOUT 120
                       PASS_REGULAR_EXPRESSION "tracked [1-9][0-9]* of [0-9]+ frames")
endif()
