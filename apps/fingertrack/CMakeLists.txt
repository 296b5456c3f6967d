file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(fingertrack ${_srcs})
# blas_first: libblas ahead of Ceres keeps torch's sgemm_ on OpenBLAS (TOOLCHAIN.md).
target_link_libraries(fingertrack PRIVATE fingertrack::blas_first fingertrack::learn fingertrack::runtime_script fingertrack::io fingertrack::sim fingertrack::analysis fingertrack::eval fingertrack::replay fingertrack::fusion fingertrack::dataset fingertrack::stream CLI11::CLI11)
target_compile_definitions(fingertrack PRIVATE FT_VERSION="${PROJECT_VERSION}")
set_target_properties(fingertrack PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
