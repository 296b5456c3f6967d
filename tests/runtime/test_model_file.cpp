// Model files: save -> load round trip, TorchScript methods vs the Eigen forward pass (C++ and
// Python), and the refusals of files that are not valid fingertrack exports.
#include <gtest/gtest.h>
#include <torch/script.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "fingertrack/core/error.h"
#include "fingertrack/runtime/model_bundle.h"
#include "fingertrack/runtime/script_model.h"
#include "runtime_test_util.h"

namespace fingertrack {
namespace {

using testing::random_bundle;
using testing::TempDir;

void expect_same_mlp(const Mlp& a, const Mlp& b) {
  ASSERT_EQ(a.layers.size(), b.layers.size());
  for (size_t i = 0; i < a.layers.size(); ++i) {
    EXPECT_EQ(a.layers[i].W, b.layers[i].W) << "layer " << i;
    EXPECT_EQ(a.layers[i].b, b.layers[i].b) << "layer " << i;
    EXPECT_EQ(a.layers[i].activation, b.layers[i].activation) << "layer " << i;
  }
}

RowMatrixXf test_inputs(int rows, int cols) {
  RowMatrixXf x(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) x(r, c) = 0.1f * std::sin(0.37f * float(r * cols + c));
  return x;
}

RowMatrixXf eigen_rows(const Mlp& net, const Normalization& n, const RowMatrixXf& x) {
  RowMatrixXf y(x.rows(), net.outputs());
  for (int r = 0; r < x.rows(); ++r)
    y.row(r) = mlp_forward(net, n, Eigen::VectorXf(x.row(r).transpose())).transpose();
  return y;
}

TEST(ModelFile, RoundTripKeepsEverything) {
  TempDir dir;
  for (bool mask : {false, true}) {
    ModelBundle b = random_bundle(11, mask);
    b.hand_model = "# not parsed by the file layer\n";
    const std::string path = dir.file(mask ? "m.pt" : "n.pt");
    save_model_file(path, b);
    const ModelBundle l = load_model_file(path);
    EXPECT_EQ(l.format_version, kModelFormatVersion);
    EXPECT_EQ(l.hand, b.hand);
    EXPECT_EQ(l.marker_names, b.marker_names);
    EXPECT_EQ(l.joint_names, b.joint_names);
    EXPECT_EQ(l.alignment_markers, b.alignment_markers);
    EXPECT_EQ(l.template_H, b.template_H);
    EXPECT_EQ(l.marker_options.marker_input_mask, mask);
    expect_same_mlp(l.marker_net, b.marker_net);
    expect_same_mlp(l.joint_net, b.joint_net);
    EXPECT_EQ(l.marker_norm.input_mean, b.marker_norm.input_mean);
    EXPECT_EQ(l.marker_norm.input_std, b.marker_norm.input_std);
    EXPECT_EQ(l.marker_norm.output_mean.size(), 0);  // identity survives as identity
    EXPECT_EQ(l.joint_norm.output_std, b.joint_norm.output_std);
    EXPECT_EQ(l.joint_norm.output_mean, b.joint_norm.output_mean);
    EXPECT_EQ(l.train_config, b.train_config);
    EXPECT_EQ(l.dataset, b.dataset);
    EXPECT_EQ(l.hand_model, b.hand_model);
    EXPECT_EQ(l.created_by, b.created_by);
    EXPECT_EQ(l.length_unit, "m");
    EXPECT_EQ(l.angle_unit, "rad");
  }
}

TEST(ModelFile, TorchScriptMatchesEigen) {
  TempDir dir;
  const ModelBundle b = random_bundle(5);
  const std::string path = dir.file("model.pt");
  save_model_file(path, b);
  const ScriptModel sm(path);
  const RowMatrixXf x = test_inputs(8, b.marker_net_inputs());
  const RowMatrixXf m_ts = sm.predict_markers(x);
  const RowMatrixXf m_eig = eigen_rows(b.marker_net, b.marker_norm, x);
  EXPECT_LT((m_ts - m_eig).cwiseAbs().maxCoeff(), 2e-6f);
  const RowMatrixXf j_ts = sm.predict_joints(m_eig);
  const RowMatrixXf j_eig = eigen_rows(b.joint_net, b.joint_norm, m_eig);
  EXPECT_LT((j_ts - j_eig).cwiseAbs().maxCoeff(), 2e-6f);
  EXPECT_LT((sm.forward(x) - j_eig).cwiseAbs().maxCoeff(), 5e-6f);
  float one[4];
  sm.run1("predict_joints", m_eig.row(0).data(), 15, one, 4);
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(one[j], j_eig(0, j), 2e-6f);
  EXPECT_THROW(sm.run("no_such_method", x), InputError);
}

// Python's torch.jit.load must read the same file and reproduce the Eigen numbers (written
// by this test) and the metadata.
TEST(ModelFile, PythonLoadsTheExport) {
  TempDir dir;
  ModelBundle b = random_bundle(9, true);
  b.hand_model = "[model]\nname = \"x\"\n";
  const std::string path = dir.file("model.pt");
  save_model_file(path, b);
  const RowMatrixXf x = test_inputs(3, b.marker_net_inputs());
  const RowMatrixXf m = eigen_rows(b.marker_net, b.marker_norm, x);
  const RowMatrixXf j = eigen_rows(b.joint_net, b.joint_norm, m);
  auto write = [&](const std::string& name, const RowMatrixXf& a) {
    std::ofstream f(dir.file(name));
    f.precision(9);
    for (int r = 0; r < a.rows(); ++r) {
      for (int c = 0; c < a.cols(); ++c) f << (c ? " " : "") << a(r, c);
      f << "\n";
    }
  };
  write("x.txt", x);
  write("m.txt", m);
  write("j.txt", j);
  const std::string script = dir.file("check.py");
  std::ofstream(script) << R"(import json, sys, torch
d = sys.argv[1]
extra = {"metadata.json": "", "hand_model.toml": ""}
m = torch.jit.load(d + "/model.pt", _extra_files=extra)
load = lambda n: torch.tensor([[float(v) for v in l.split()] for l in open(d + "/" + n)])
x, em, ej = load("x.txt"), load("m.txt"), load("j.txt")
with torch.no_grad():
    pm = m.predict_markers(x)
    pj = m.predict_joints(em)
    pf = m(x)
meta = json.loads(extra["metadata.json"])
assert meta["format"] == "fingertrack-model" and meta["format_version"] == 1, meta
assert list(m.marker_names) == meta["marker_names"] == ["A0", "A1", "A2", "T0", "T1"]
assert list(m.joint_names) == ["j0.x", "j0.y", "j1.y", "j2.x"]
assert m.marker_input_mask and not m.training
hm = extra["hand_model.toml"]
hm = hm.decode() if isinstance(hm, bytes) else hm
assert 'name = "x"' in hm, hm
print("max_diff %.3g %.3g %.3g" % ((pm - em).abs().max(), (pj - ej).abs().max(), (pf - ej).abs().max()))
)";
  const std::string cmd = std::string(FT_PYTHON) + " " + script + " " + dir.path() + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[512];
  while (fgets(buf, sizeof buf, p)) out += buf;
  ASSERT_EQ(pclose(p), 0) << out;
  double dm = 1, dj = 1, df = 1;
  ASSERT_EQ(std::sscanf(out.c_str() + out.find("max_diff"), "max_diff %lf %lf %lf", &dm, &dj, &df),
            3)
      << out;
  // Inputs went through a 9-digit text round trip.
  EXPECT_LT(dm, 1e-5) << out;
  EXPECT_LT(dj, 1e-5) << out;
  EXPECT_LT(df, 1e-5) << out;
}

void expect_load_error(const std::string& path, const std::string& needle) {
  try {
    load_model_file(path);
    ADD_FAILURE() << "loaded " << path;
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    EXPECT_NE(what.find(path), std::string::npos) << what;
  }
}

TEST(ModelFile, RefusesFilesThatAreNotExports) {
  TempDir dir;
  expect_load_error(dir.file("missing.pt"), "does not exist");
  std::ofstream(dir.file("text.pt")) << "hello\n";
  expect_load_error(dir.file("text.pt"), "not a TorchScript model file");

  // A valid TorchScript module that is not a fingertrack export.
  torch::jit::Module other("Other");
  other.register_parameter("w", torch::ones({2, 2}), false);
  other.define("def forward(self, x: Tensor) -> Tensor:\n    return x * self.w\n");
  other.save(dir.file("other.pt"));
  expect_load_error(dir.file("other.pt"), "not a fingertrack export");
}

// Rewrites metadata.json of a valid export (the module itself unchanged).
std::string with_metadata(const TempDir& dir, const std::string& name,
                          const std::function<void(std::string&)>& edit) {
  const std::string src = dir.file("good.pt");
  if (!path_exists(src)) save_model_file(src, random_bundle(2));
  torch::jit::ExtraFilesMap extra{{"metadata.json", ""}, {"hand_model.toml", ""},
                                  {"train_config.toml", ""}, {"dataset.txt", ""}};
  torch::jit::Module m = torch::jit::load(src, torch::kCPU, extra);
  edit(extra["metadata.json"]);
  const std::string out = dir.file(name);
  m.save(out, extra);
  return out;
}

void replace(std::string& s, const std::string& from, const std::string& to) {
  const size_t p = s.find(from);
  ASSERT_NE(p, std::string::npos) << from;
  s.replace(p, from.size(), to);
}

TEST(ModelFile, RefusesUnknownVersionAndInconsistentShapes) {
  TempDir dir;
  expect_load_error(with_metadata(dir, "v2.pt",
                                  [](std::string& s) {
                                    replace(s, "\"format_version\": 1", "\"format_version\": 2");
                                  }),
                    "format version 2 is not supported");
  expect_load_error(with_metadata(dir, "names.pt",
                                  [](std::string& s) { replace(s, "\"T1\"", "\"T1\", \"T2\""); }),
                    "template_H has 5 markers, marker_names has 6");
  expect_load_error(with_metadata(dir, "act.pt",
                                  [](std::string& s) {
                                    // The TorchScript code ends in a linear layer; claiming
                                    // relu must be caught by the method check.
                                    const size_t p = s.rfind("\"linear\"");
                                    s.replace(p, 8, "\"relu\"");
                                  }),
                    "disagrees with the weights and activations");
  expect_load_error(with_metadata(dir, "json.pt", [](std::string& s) { s = "{not json"; }),
                    "metadata.json is not valid JSON");
}

TEST(ModelFile, OverflowingWeightsAreNamedAsSuch) {
  TempDir dir;
  save_model_file(dir.file("good.pt"), random_bundle(2));
  torch::jit::ExtraFilesMap extra{{"metadata.json", ""}, {"hand_model.toml", ""},
                                  {"train_config.toml", ""}, {"dataset.txt", ""}};
  torch::jit::Module m = torch::jit::load(dir.file("good.pt"), torch::kCPU, extra);
  {
    torch::NoGradGuard no_grad;
    for (const auto& p : m.named_parameters()) p.value.fill_(1e30f);
  }
  m.save(dir.file("huge.pt"), extra);
  expect_load_error(dir.file("huge.pt"), "non-finite outputs on a small test input");
}

TEST(ModelFile, FieldsOfTheWrongTypeAreInputErrors) {
  // nlohmann's value() throws its own type_error here; it must reach the caller as a file
  // problem (the C API maps InputError to FT_ERROR_MODEL, anything else to INTERNAL).
  TempDir dir;
  expect_load_error(with_metadata(dir, "mask.pt",
                                  [](std::string& s) {
                                    replace(s, "\"marker_input_mask\": false",
                                            "\"marker_input_mask\": \"no\"");
                                  }),
                    "metadata.json has a field of the wrong type");
  expect_load_error(with_metadata(dir, "format.pt",
                                  [](std::string& s) {
                                    replace(s, "\"format\": \"fingertrack-model\"",
                                            "\"format\": 7");
                                  }),
                    "metadata.json has a field of the wrong type");
  expect_load_error(with_metadata(dir, "units.pt",
                                  [](std::string& s) {
                                    replace(s, "\"units\": {", "\"units\": 5, \"old_units\": {");
                                  }),
                    "metadata.json has a field of the wrong type");
}

TEST(ModelFile, SaveRefusesAnInvalidBundleAndLeavesNoFile) {
  TempDir dir;
  ModelBundle b = random_bundle();
  b.joint_names.pop_back();
  EXPECT_THROW(save_model_file(dir.file("bad.pt"), b), InputError);
  EXPECT_FALSE(path_exists(dir.file("bad.pt")));
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

}  // namespace
}  // namespace fingertrack
