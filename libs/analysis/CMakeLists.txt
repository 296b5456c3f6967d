# Analysis of recorded or simulated data that is not model scoring: motion statistics
# (`fingertrack motion stats`, figures through a Python script). Torch-, Ceres- and sim-free.
find_package(nlohmann_json 3 REQUIRED)
ft_add_library(analysis DEPS fingertrack::core fingertrack::io PRIVATE_DEPS nlohmann_json::nlohmann_json)
