ft_add_library(io DEPS fingertrack::hand PRIVATE_DEPS hdf5::hdf5_cpp hdf5::hdf5 tomlplusplus::tomlplusplus)
