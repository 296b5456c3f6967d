# Datasets from recipes (datasets/<name>/dataset.toml): import, per-subject calibration,
# fusion, manifest, card, splits, verification. On top of fusion + io (and sim for
# simulated recipes); no torch.
find_package(nlohmann_json 3 REQUIRED)
ft_add_library(dataset DEPS fingertrack::fusion fingertrack::sim fingertrack::io PRIVATE_DEPS nlohmann_json::nlohmann_json)
# The card's plot script (scripts/plot_dataset.py) lives in the source tree.
target_compile_definitions(ft_dataset PRIVATE FT_DATASET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
