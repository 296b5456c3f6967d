ft_add_library(hand DEPS fingertrack::core PRIVATE_DEPS tomlplusplus::tomlplusplus)
# The same sources, and core's TOML reader, once more for libfingertrack.so / .a (libs/runtime),
# with toml++ header-only: the embedded runtime must not need libtomlplusplus.so.
file(GLOB _hand_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(ft_hand_embedded OBJECT ${_hand_srcs} ${PROJECT_SOURCE_DIR}/libs/core/src/toml_reader.cpp)
target_include_directories(ft_hand_embedded PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ft_hand_embedded PUBLIC fingertrack::core)
target_compile_definitions(ft_hand_embedded PRIVATE TOML_HEADER_ONLY=1)
target_compile_options(ft_hand_embedded PRIVATE -fno-gnu-unique -ffunction-sections -fdata-sections)
