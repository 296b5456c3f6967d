ft_add_library(learn DEPS fingertrack::hand fingertrack::io fingertrack::runtime PRIVATE_DEPS "${TORCH_LIBRARIES}" tomlplusplus::tomlplusplus)
# The plot script and the reference training config live in the source tree.
target_compile_definitions(ft_learn PRIVATE FT_LEARN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
