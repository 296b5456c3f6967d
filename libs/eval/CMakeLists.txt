ft_add_library(eval DEPS fingertrack::learn fingertrack::runtime fingertrack::fusion)
