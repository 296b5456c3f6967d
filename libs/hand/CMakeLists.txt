ft_add_library(hand DEPS fingertrack::core PRIVATE_DEPS tomlplusplus::tomlplusplus)
