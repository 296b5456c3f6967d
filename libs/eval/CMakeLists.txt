find_package(nlohmann_json 3 REQUIRED)
ft_add_library(eval DEPS fingertrack::occlusion fingertrack::runtime fingertrack::replay fingertrack::fusion fingertrack::view PRIVATE_DEPS nlohmann_json::nlohmann_json)
