// `fingertrack inspect PATH`: what a session file holds (attributes, groups, occlusion
// statistics), or, for a manifest / dataset folder, one line per session and totals.
#include <iostream>
#include <memory>

#include "commands.h"
#include "fingertrack/io/describe.h"

namespace fingertrack::cli {

void add_inspect_command(CLI::App& app) {
  auto opt = std::make_shared<DescribeOptions>();
  CLI::App* sub = app.add_subcommand(
      "inspect", "Describe a session file (groups, markers, occlusions), or a dataset manifest");
  sub->add_option("path", opt->path, "Session .h5 file, manifest .toml or dataset folder")->required();
  sub->add_option("--short", opt->short_threshold_s,
                  "Occlusions shorter than this many seconds count as short")
      ->capture_default_str();
  sub->callback([opt] { describe_path(*opt, std::cout); });
}

}  // namespace fingertrack::cli
