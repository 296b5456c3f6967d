// `fingertrack export`: write the runtime's model file (one TorchScript file with both
// networks and the metadata), either from a training run or from the reference system's
// pretrained models (shared/data/pavllo2018).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.h"
#include "fingertrack/core/data_files.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/learn/export.h"
#include "fingertrack/runtime/model_bundle.h"
#include "fingertrack/runtime/reference_model.h"
#include "fingertrack/runtime/script_model.h"

namespace fingertrack::cli {
namespace {

struct ExportCommand {
  std::string run;             // training run directory
  std::string from_reference;  // folder with marker_model.bin, joint_model.bin, hand.csv
  std::string out;             // model file to write (.pt)
  // Hand model stored with a reference conversion (post-processing and BVH need it).
  std::string hand_model = core::data_file("configs/hand/pavllo2018.toml");
  bool no_hand_model = false;  // reference conversion without hand model
  bool force = false;          // replace an existing output file

  void validate() const {
    FT_CHECK_INPUT(run.empty() != from_reference.empty(), "export",
                   "give exactly one of --run RUN or --from-reference DIR");
    FT_CHECK_INPUT(!out.empty(), "export", "--out MODEL.pt is required");
    core::check_output_file(out, force);
  }

  void execute() const {
    validate();
    runtime::ModelBundle b;
    if (!run.empty()) {
      b = learn::bundle_from_run(run);
      const std::string note = learn::unfinished_run_note(run);
      if (!note.empty()) core::log_warn(note);
      b.created_by = "fingertrack " FT_VERSION " export --run " + run;
    } else {
      std::string text;
      if (!no_hand_model) {
        FT_CHECK_INPUT(core::path_exists(hand_model), hand_model,
                       "hand model config not found (run from the project root, pass "
                       "--hand-model PATH, or --no-hand-model)");
        text = core::read_text_file(hand_model);
      }
      b = runtime::load_reference_model(from_reference, text, hand_model);
      b.created_by = "fingertrack " FT_VERSION " export --from-reference " + from_reference;
    }
    // Read it back the way the runtime will, and run its TorchScript methods against the
    // weights, before it takes the final name: a file that does not load or whose script
    // disagrees is not an export, and an existing model stays untouched.
    core::AtomicOutput staged(out);
    runtime::save_model_file(staged.temp_path(), b);
    const runtime::ModelBundle check = runtime::check_model_file(staged.temp_path());
    staged.commit();
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(out, ec);
    std::printf("wrote %s (%.1f KiB)\n", out.c_str(), ec ? 0.0 : double(bytes) / 1024.0);
    std::fputs(check.describe().c_str(), stdout);
  }
};

}  // namespace

void add_export_command(CLI::App& app) {
  auto cmd = std::make_shared<ExportCommand>();
  CLI::App* sub = app.add_subcommand(
      "export", "Write the runtime model file (TorchScript + metadata) from a training run or "
                "from the reference pretrained models");
  sub->add_option("--run", cmd->run, "Training run directory (from `fingertrack train`)");
  sub->add_option("--from-reference", cmd->from_reference,
                  "Folder with the reference marker_model.bin, joint_model.bin and hand.csv "
                  "(e.g. ../shared/data/pavllo2018)");
  sub->add_option("--out", cmd->out, "Model file to write (e.g. model.pt)")->required();
  sub->add_option("--hand-model", cmd->hand_model,
                  "Hand model stored with a reference conversion")
      ->capture_default_str();
  sub->add_flag("--no-hand-model", cmd->no_hand_model,
                "Reference conversion without a hand model");
  sub->add_flag("--force", cmd->force, "Replace an existing output file");
  sub->callback([cmd] { cmd->execute(); });
}

}  // namespace fingertrack::cli
