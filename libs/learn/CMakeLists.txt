ft_add_library(learn DEPS fingertrack::hand fingertrack::io fingertrack::runtime fingertrack::occlusion PRIVATE_DEPS "${TORCH_LIBRARIES}" tomlplusplus::tomlplusplus)
