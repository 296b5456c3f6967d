// `fingertrack inspect PATH`: what a session file holds (attributes, groups, occlusion
// statistics), for a manifest / dataset folder one line per session and totals, or what an
// exported model file (.pt) holds.
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "fingertrack/io/describe.h"
#include "fingertrack/runtime/model_bundle.h"

namespace fingertrack::cli {

void add_inspect_command(CLI::App& app) {
  auto opt = std::make_shared<DescribeOptions>();
  CLI::App* sub = app.add_subcommand(
      "inspect", "Describe a session file (groups, markers, occlusions), a dataset manifest or a "
                 "model file");
  sub->add_option("path", opt->path, "Session .h5 file, manifest .toml, dataset folder or model .pt")->required();
  sub->add_option("--short", opt->short_threshold_s,
                  "Occlusions shorter than this many seconds count as short")
      ->capture_default_str();
  sub->callback([opt] {
    if (std::filesystem::path(opt->path).extension() == ".pt") {
      const ModelBundle b = load_model_file(opt->path);
      std::cout << opt->path << ": fingertrack model file\n" << b.describe();
    } else {
      describe_path(*opt, std::cout);
    }
  });
}

}  // namespace fingertrack::cli
