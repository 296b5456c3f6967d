# The runtime must not pull in Ceres (TOOLCHAIN.md, BLAS).
ft_add_library(runtime DEPS fingertrack::hand PRIVATE_DEPS "${TORCH_LIBRARIES}")
