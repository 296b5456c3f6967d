// Seed corpus of fuzz_model_file: small model files of every marker net kind as the runtime
// reads them (metadata.json + weights.bin + text entries under one folder, stored; plain and
// zip64 records), and copies of real exports given on the command line.
//   fuzz_make_model_seeds <out dir> [REAL.pt ...]
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "../libs/runtime/src/model_file_util.h"
#include "random_nets.h"
#include "zip_test_writer.h"

namespace fs = std::filesystem;
using namespace fingertrack;

namespace {

runtime::ModelBundle small_bundle(uint32_t seed) {
  runtime::ModelBundle b;
  b.marker_names = {"A0", "A1", "A2", "T0", "T1"};
  b.alignment_markers = {0, 1, 2};
  b.template_H.resize(3, 5);
  b.template_H << 0.00f, -0.03f, -0.01f, 0.00f, 0.01f, -0.08f, 0.00f, -0.09f, -0.18f, -0.15f,
      -0.03f, 0.00f, 0.03f, 0.01f, 0.09f;
  b.joint_names = {"j0.x", "j0.y"};
  b.marker_net = testing::random_mlp({15, 6, 15}, seed);
  b.joint_net = testing::random_mlp({15, 4, 2}, seed + 1);
  b.marker_norm.input_std = Eigen::VectorXf::Constant(15, 0.05f);
  return b;
}

std::string model_zip(const runtime::ModelBundle& b, bool zip64) {
  const runtime::detail::ModelFileParts p = runtime::detail::model_file_parts(b);
  std::vector<testing::Item> items = {{"m/version", "3\n"},
                                      {"m/extra/metadata.json", p.metadata.dump(2)},
                                      {"m/extra/weights.bin", p.weights_bin}};
  for (const auto& [name, text] : p.extra) items.push_back({"m/extra/" + name, text});
  return testing::make_zip(items, zip64);
}

void put(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: fuzz_make_model_seeds <out dir> [REAL.pt ...]\n";
    return 2;
  }
  const fs::path out = argv[1];
  runtime::ModelBundle mlp = small_bundle(1);
  runtime::ModelBundle markers_only = mlp;
  markers_only.joint_net = runtime::Mlp();
  markers_only.joint_names.clear();
  runtime::ModelBundle gru = testing::with_random_gru(small_bundle(2), {6}, 3);
  runtime::ModelBundle tcn = testing::with_random_tcn(small_bundle(4), {6, 5}, 5);
  int n = 0;
  for (const runtime::ModelBundle* b : {&mlp, &markers_only, &gru, &tcn})
    for (bool zip64 : {false, true}) put(out / ("synthetic_" + std::to_string(n++) + ".pt"), model_zip(*b, zip64));
  for (int i = 2; i < argc; ++i) {
    std::ifstream f(argv[i], std::ios::binary);
    std::ostringstream ss;
    ss << f.rdbuf();
    put(out / ("real_" + std::to_string(i - 2) + ".pt"), ss.str());
  }
  std::cout << "wrote " << n + argc - 2 << " model seeds into " << out << "\n";
  return 0;
}
