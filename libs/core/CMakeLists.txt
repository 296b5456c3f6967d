# toml++: fingertrack/core/toml_reader.h includes it; a library using the reader links
# tomlplusplus::tomlplusplus itself (io does so publicly) for the TOML_HEADER_ONLY=0 /
# TOML_SHARED_LIB definitions core was built with. Private here, so that core's other users
# (the runtime) keep their flags and the embedded runtime needs no libtomlplusplus.so.
ft_add_library(core DEPS Eigen3::Eigen PRIVATE_DEPS tomlplusplus::tomlplusplus)
