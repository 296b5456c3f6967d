# libFuzzer targets for the recording parsers (C3D, BVH, Qualisys TSV / CSV, mapping TOML) and
# the runtime's model-file reader (zip archive, metadata.json, weights.bin).
# A standalone project, built with clang apart from the main build (which uses g++ and
# pulls in torch): it compiles only libs/core and the parser sources of libs/io.
#   CC=clang CXX=clang++ cmake -S fuzz -B build-fuzz && cmake --build build-fuzz
# scripts/fuzz.sh builds, makes the seed corpora and runs every target.
cmake_minimum_required(VERSION 3.20)
project(fingertrack_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "libFuzzer needs clang: configure with CXX=clang++")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

set(FT_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/..)
file(GLOB _core_srcs ${FT_ROOT}/libs/core/src/*.cpp)
file(GLOB _io_srcs
  ${FT_ROOT}/libs/io/src/c3d*.cpp ${FT_ROOT}/libs/io/src/bvh*.cpp
  ${FT_ROOT}/libs/io/src/marker_table*.cpp ${FT_ROOT}/libs/io/src/mapping*.cpp
  ${FT_ROOT}/libs/io/src/recording.cpp)

# Sanitizers without the fuzzer main in the library; UB aborts instead of printing.
set(_san -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_library(ft_fuzz_parsers STATIC ${_core_srcs} ${_io_srcs})
target_include_directories(ft_fuzz_parsers PUBLIC ${FT_ROOT}/libs/core/include ${FT_ROOT}/libs/io/include
                           ${FT_ROOT}/libs/hand/include)
target_link_libraries(ft_fuzz_parsers PUBLIC Eigen3::Eigen PRIVATE tomlplusplus::tomlplusplus)
target_compile_options(ft_fuzz_parsers PUBLIC ${_san} -fsanitize=fuzzer-no-link)
target_link_options(ft_fuzz_parsers PUBLIC ${_san})

foreach(t c3d bvh marker_table mapping)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE ft_fuzz_parsers)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()

# Writes the seed corpora (valid files of every kind) into a directory.
add_executable(fuzz_make_seeds make_seeds.cpp)
target_include_directories(fuzz_make_seeds PRIVATE ${FT_ROOT}/tests/io)
target_link_libraries(fuzz_make_seeds PRIVATE ft_fuzz_parsers)

# The runtime's torch-free model-file reader and the network kinds it builds.
set(_rt ${FT_ROOT}/libs/runtime/src)
add_library(ft_fuzz_runtime STATIC ${_core_srcs} ${_rt}/zip_reader.cpp ${_rt}/model_file.cpp
            ${_rt}/model_bundle.cpp ${_rt}/net_registry.cpp ${_rt}/net_mlp.cpp ${_rt}/net_gru.cpp
            ${_rt}/net_tcn.cpp ${_rt}/dense_kernel.cpp)
target_include_directories(ft_fuzz_runtime PUBLIC ${FT_ROOT}/libs/core/include ${FT_ROOT}/libs/runtime/include)
target_link_libraries(ft_fuzz_runtime PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_options(ft_fuzz_runtime PUBLIC ${_san} -fsanitize=fuzzer-no-link)
target_link_options(ft_fuzz_runtime PUBLIC ${_san})
add_executable(fuzz_model_file fuzz_model_file.cpp)
target_link_libraries(fuzz_model_file PRIVATE ft_fuzz_runtime)
target_link_options(fuzz_model_file PRIVATE -fsanitize=fuzzer)
add_executable(fuzz_make_model_seeds make_model_seeds.cpp)
target_include_directories(fuzz_make_model_seeds PRIVATE ${FT_ROOT}/tests/runtime)
target_link_libraries(fuzz_make_model_seeds PRIVATE ft_fuzz_runtime)
