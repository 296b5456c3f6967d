// `fingertrack inspect PATH`: what a session file holds (attributes, groups, occlusion
// statistics), for a manifest / dataset folder one line per session and totals, or what an
// exported model file (.pt) holds, checked the way `export` checks what it writes.
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/describe.h"
#include "fingertrack/runtime/model_bundle.h"
#include "fingertrack/runtime/script_model.h"
#include "import_options_cli.h"

namespace fingertrack::cli {
namespace {

// A model file: the runtime's reading plus the TorchScript check; a file written before
// weights.bin existed is read through torch and said so. --upgrade writes it again.
void inspect_model(const std::string& path, const std::string& upgrade) {
  const bool plain = runtime::model_file_has_plain_weights(path);
  const runtime::ModelBundle b = plain ? runtime::check_model_file(path) : runtime::load_model_file_torch(path);
  std::cout << path << ": fingertrack model file\n" << b.describe();
  std::cout << (plain ? "  runtime         reads it without libtorch; its TorchScript agrees with the weights\n"
                      : "  runtime         cannot read it: written by an older fingertrack (no weights.bin); "
                        "re-export it or use --upgrade NEW.pt\n");
  if (upgrade.empty()) return;
  core::check_output_file(upgrade, false);
  FT_CHECK_INPUT(!core::same_path(upgrade, path), upgrade, "is the input of this command");
  runtime::save_model_file(upgrade, b);
  runtime::check_model_file(upgrade);
  std::cout << "wrote " << upgrade << "\n";
}

}  // namespace

void add_inspect_command(CLI::App& app) {
  auto opt = std::make_shared<io::DescribeOptions>();
  auto upgrade = std::make_shared<std::string>();
  CLI::App* sub = app.add_subcommand(
      "inspect", "Describe a session file (groups, markers, occlusions), a dataset manifest, a "
                 "model file or a marker recording");
  sub->add_option("path", opt->path,
                  "Session .h5 file, manifest .toml, dataset folder, model .pt, or a marker recording (.c3d, .tsv, "
                  ".csv)")
      ->required();
  // How marker recordings are read; not --map: inspect shows a recording's own names.
  auto mapping = std::make_shared<std::string>();
  add_import_options(sub, mapping.get(), &opt->file);
  sub->remove_option(sub->get_option("--map"));
  sub->add_option("--short", opt->short_threshold_s,
                  "Occlusions shorter than this many seconds count as short")
      ->capture_default_str();
  sub->add_option("--upgrade", *upgrade,
                  "Model files: write the model again as this new .pt in the current layout (for "
                  "files the runtime refuses as written by an older fingertrack)");
  sub->callback([opt, upgrade] {
    if (std::filesystem::path(opt->path).extension() == ".pt") {
      inspect_model(opt->path, *upgrade);
    } else {
      FT_CHECK_INPUT(upgrade->empty(), "inspect", "--upgrade applies to model files (.pt) only");
      io::describe_path(*opt, std::cout);
    }
  });
}

}  // namespace fingertrack::cli
