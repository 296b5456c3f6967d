# toml++ is public: fingertrack/core/toml_reader.h includes it, and its users need the same
# TOML_HEADER_ONLY=0 / TOML_SHARED_LIB definitions the library was built with.
ft_add_library(io DEPS fingertrack::hand tomlplusplus::tomlplusplus PRIVATE_DEPS hdf5::hdf5_cpp hdf5::hdf5)
