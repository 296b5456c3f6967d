find_package(nlohmann_json 3 REQUIRED)
ft_add_library(eval DEPS fingertrack::learn fingertrack::runtime fingertrack::fusion PRIVATE_DEPS "${TORCH_LIBRARIES}" nlohmann_json::nlohmann_json)
# The report finds scripts/plot_report.py and the reference models (../shared/data/pavllo2018)
# beside the source tree.
target_compile_definitions(ft_eval PRIVATE FT_EVAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
