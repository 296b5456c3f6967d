ft_add_library(sim DEPS fingertrack::hand fingertrack::io PRIVATE_DEPS tomlplusplus::tomlplusplus)
