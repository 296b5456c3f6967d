find_package(nlohmann_json 3 REQUIRED)
ft_add_library(sim DEPS fingertrack::hand fingertrack::io PRIVATE_DEPS tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)
