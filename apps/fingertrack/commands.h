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
void add_stream_command(CLI::App& app);
void add_dataset_command(CLI::App& app);
void add_motion_import_command(CLI::App& app);
void add_motion_stats_command(CLI::App& app);

// The `motion` subcommand group (motion import, motion stats, ...): the existing one, or a
// new one the first time it is asked for.
inline CLI::App& motion_command(CLI::App& app) {
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    if (sub->get_name() == "motion") return *sub;
  CLI::App* motion = app.add_subcommand("motion", "Motion sources: import recorded motion, compare statistics");
  motion->require_subcommand(1);
  return *motion;
}
void add_model_command(CLI::App& app);
void add_view_command(CLI::App& app);

// Seeds and counts: CLI::NonNegativeNumber names its range up to the largest double (a
// 300-digit number) when it refuses "-1".
inline CLI::Validator non_negative_integer() {
  return CLI::Validator(
      [](std::string& s) {
        const bool digits = !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
        return digits ? std::string() : "'" + s + "' is not a whole number >= 0";
      },
      "NONNEGATIVE", "NON_NEGATIVE_INTEGER");
}

}  // namespace fingertrack::cli
