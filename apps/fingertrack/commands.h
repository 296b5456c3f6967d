#pragma once
// Each command adds its subcommand to the CLI11 app. The subcommand's callback runs the
// command; it reports failure by throwing (fingertrack::InputError for user errors), and
// main turns that into a one-line message and a non-zero exit.
#include <CLI/CLI.hpp>

namespace fingertrack::cli {

void add_simulate_command(CLI::App& app);
void add_inspect_command(CLI::App& app);
void add_fuse_command(CLI::App& app);
void add_evaluate_command(CLI::App& app);
void add_train_command(CLI::App& app);

void add_export_command(CLI::App& app);
void add_track_command(CLI::App& app);
void add_model_command(CLI::App& app);

}  // namespace fingertrack::cli
