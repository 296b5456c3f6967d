find_package(nlohmann_json 3 REQUIRED)
ft_add_library(sim DEPS fingertrack::hand fingertrack::io PRIVATE_DEPS tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)
# The motion-stats report finds scripts/plot_motion_stats.py in the source tree.
target_compile_definitions(ft_sim PRIVATE FT_SIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
