ft_add_library(occlusion DEPS fingertrack::core)
