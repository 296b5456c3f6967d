// fingertrack: marker-based finger tracking toolkit (thin main: parse, dispatch, report).
#include <cstdio>
#include <exception>

#include "commands.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/log.h"

int main(int argc, char** argv) {
  using namespace fingertrack;
  CLI::App app{"fingertrack " FT_VERSION
               ": marker-based finger tracking (Pavllo et al., IEEE VR 2018)"};
  app.require_subcommand(1);
  bool quiet = false, verbose = false;
  app.add_flag("-q,--quiet", quiet, "Only print errors");
  app.add_flag("-v,--verbose", verbose, "Print debug messages");
  app.parse_complete_callback([&] {
    core::set_log_level(quiet ? core::LogLevel::kError : verbose ? core::LogLevel::kDebug : core::LogLevel::kInfo);
  });
  cli::add_simulate_command(app);
  cli::add_inspect_command(app);
  cli::add_fuse_command(app);
  cli::add_evaluate_command(app);
  cli::add_train_command(app);
  cli::add_export_command(app);
  cli::add_track_command(app);
  cli::add_stream_command(app);
  cli::add_dataset_command(app);
  cli::add_motion_import_command(app);
  cli::add_motion_stats_command(app);
  cli::add_model_command(app);
  cli::add_view_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const core::InputError& e) {
    std::fprintf(stderr, "fingertrack: error: %s\n", core::one_line_message(e.what()).c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fingertrack: error: %s\n", core::one_line_message(e.what()).c_str());
    return 2;
  }
  return 0;
}
