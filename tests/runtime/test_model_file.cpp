// Model files: save -> load round trip, TorchScript methods vs the Eigen forward pass (C++ and
// Python), and the refusals of files that are not valid fingertrack exports.
#include <gtest/gtest.h>
#include <torch/script.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>

#include "fingertrack/core/error.h"
#include "fingertrack/runtime/model_bundle.h"
#include "fingertrack/runtime/script_model.h"
#include "fingertrack/runtime/tracker.h"
#include "runtime_test_util.h"

namespace fingertrack::runtime {
namespace {

using json = nlohmann::json;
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
    expect_same_mlp(std::get<Mlp>(l.marker_net), std::get<Mlp>(b.marker_net));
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
  const RowMatrixXf m_eig = eigen_rows(std::get<Mlp>(b.marker_net), b.marker_norm, x);
  EXPECT_LT((m_ts - m_eig).cwiseAbs().maxCoeff(), 2e-6f);
  const RowMatrixXf j_ts = sm.predict_joints(m_eig);
  const RowMatrixXf j_eig = eigen_rows(b.joint_net, b.joint_norm, m_eig);
  EXPECT_LT((j_ts - j_eig).cwiseAbs().maxCoeff(), 2e-6f);
  EXPECT_LT((sm.forward(x) - j_eig).cwiseAbs().maxCoeff(), 5e-6f);
  float one[4];
  sm.run1("predict_joints", m_eig.row(0).data(), 15, one, 4);
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(one[j], j_eig(0, j), 2e-6f);
  EXPECT_THROW(sm.run("no_such_method", x), core::InputError);
}

// Runs `script DIR` with the system Python (python3-torch); its exit status, output in *out.
int run_python(const std::string& script, const std::string& dir, std::string* out) {
  const std::string cmd = std::string(FT_PYTHON) + " " + script + " " + dir + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  char buf[512];
  while (fgets(buf, sizeof buf, p)) *out += buf;
  return pclose(p);
}

void write_rows(const std::string& path, const RowMatrixXf& a) {
  std::ofstream f(path);
  f.precision(9);
  for (int r = 0; r < a.rows(); ++r) {
    for (int c = 0; c < a.cols(); ++c) f << (c ? " " : "") << a(r, c);
    f << "\n";
  }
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
  const RowMatrixXf m = eigen_rows(std::get<Mlp>(b.marker_net), b.marker_norm, x);
  const RowMatrixXf j = eigen_rows(b.joint_net, b.joint_norm, m);
  auto write = [&](const std::string& name, const RowMatrixXf& a) { write_rows(dir.file(name), a); };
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
assert meta["format"] == "fingertrack-model" and meta["format_version"] == 2, meta
assert meta["marker_kind"] == "mlp" and meta["marker_contract"] == "stateless", meta
assert list(m.marker_names) == meta["marker_names"] == ["A0", "A1", "A2", "T0", "T1"]
assert list(m.joint_names) == ["j0.x", "j0.y", "j1.y", "j2.x"]
assert m.marker_input_mask and not m.training
hm = extra["hand_model.toml"]
hm = hm.decode() if isinstance(hm, bytes) else hm
assert 'name = "x"' in hm, hm
# weights.bin, read the documented way (zip entry + metadata.json's index), holds the module's
# tensors value for value.
import struct, zipfile
z = zipfile.ZipFile(d + "/model.pt")
(wname,) = [n for n in z.namelist() if n.endswith("/extra/weights.bin")]
assert z.getinfo(wname).compress_type == zipfile.ZIP_STORED
wb = z.read(wname)
index = meta["weights"]
assert index["dtype"] == "float32" and index["byte_order"] == "little" and index["bytes"] == len(wb)
tensors = dict(m.named_parameters())
tensors.update(dict(m.named_buffers()))
assert len(index["tensors"]) == len(tensors), (len(index["tensors"]), len(tensors))
for t in index["tensors"]:
    n = 1
    for s in t["shape"]:
        n *= s
    v = torch.tensor(struct.unpack_from("<%df" % n, wb, t["offset"])).reshape(t["shape"])
    assert torch.equal(v, tensors[t["name"]]), t["name"]
print("max_diff %.3g %.3g %.3g" % ((pm - em).abs().max(), (pj - ej).abs().max(), (pf - ej).abs().max()))
)";
  std::string out;
  ASSERT_EQ(run_python(script, dir.path(), &out), 0) << out;
  double dm = 1, dj = 1, df = 1;
  ASSERT_EQ(std::sscanf(out.c_str() + out.find("max_diff"), "max_diff %lf %lf %lf", &dm, &dj, &df),
            3)
      << out;
  // Inputs went through a 9-digit text round trip.
  EXPECT_LT(dm, 1e-5) << out;
  EXPECT_LT(dj, 1e-5) << out;
  EXPECT_LT(df, 1e-5) << out;
}

// The extra files of an export, to read and write it again through torch (weights.bin kept).
torch::jit::ExtraFilesMap all_extra_files() {
  return {{"metadata.json", ""},     {"weights.bin", ""}, {"hand_model.toml", ""},
          {"train_config.toml", ""}, {"dataset.txt", ""}};
}

void expect_error(const std::function<void()>& f, const std::string& path, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "loaded " << path;
  } catch (const core::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}
// The runtime's reading (no TorchScript interpreter).
void expect_load_error(const std::string& path, const std::string& needle) {
  expect_error([&] { load_model_file(path); }, path, needle);
}
// What export / inspect run: the runtime's reading plus the TorchScript checks.
void expect_check_error(const std::string& path, const std::string& needle) {
  expect_error([&] { check_model_file(path); }, path, needle);
}

TEST(ModelFile, RefusesFilesThatAreNotExports) {
  TempDir dir;
  expect_load_error(dir.file("missing.pt"), "does not exist");
  std::filesystem::create_directories(dir.file("run"));  // a training run given as the model
  expect_load_error(dir.file("run"), "is a folder, not a model file (a training run? write its model file with "
                                     "`fingertrack export --run");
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
                          const std::function<void(std::string&)>& edit, bool gru = false) {
  const std::string src = dir.file(gru ? "good_gru.pt" : "good.pt");
  if (!core::path_exists(src))
    save_model_file(src, gru ? testing::random_gru_bundle(2) : random_bundle(2));
  torch::jit::ExtraFilesMap extra = all_extra_files();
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
  expect_load_error(with_metadata(dir, "v3.pt",
                                  [](std::string& s) {
                                    replace(s, "\"format_version\": 2", "\"format_version\": 3");
                                  }),
                    "format version 3 is not supported");
  expect_load_error(with_metadata(dir, "names.pt",
                                  [](std::string& s) { replace(s, "\"T1\"", "\"T1\", \"T2\""); }),
                    "template_H has 5 markers, marker_names has 6");
  const std::string act = with_metadata(dir, "act.pt", [](std::string& s) {
    // The TorchScript code ends in a linear layer; claiming relu must be caught by the method
    // check (which needs the interpreter: the runtime reads the metadata as it is).
    const size_t p = s.rfind("\"linear\"");
    s.replace(p, 8, "\"relu\"");
  });
  EXPECT_NO_THROW(load_model_file(act));
  expect_check_error(act, "disagrees with the weights and activations");
  expect_load_error(with_metadata(dir, "json.pt", [](std::string& s) { s = "{not json"; }),
                    "metadata.json is not valid JSON");
}

TEST(ModelFile, OverflowingWeightsAreNamedAsSuch) {
  TempDir dir;
  ModelBundle b = random_bundle(2);
  for (Mlp* net : {&std::get<Mlp>(b.marker_net), &b.joint_net})
    for (DenseLayer& l : net->layers) {
      l.W.setConstant(1e30f);
      l.b.setConstant(1e30f);
    }
  save_model_file(dir.file("huge.pt"), b);
  expect_check_error(dir.file("huge.pt"), "non-finite outputs on a small test input");
}

// weights.bin and the module's own tensors are two copies: the check compares them.
TEST(ModelFile, PlainWeightsThatDifferFromTheModuleAreRefusedByTheCheck) {
  TempDir dir;
  save_model_file(dir.file("good.pt"), random_bundle(2));
  EXPECT_NO_THROW(check_model_file(dir.file("good.pt")));
  torch::jit::ExtraFilesMap extra = all_extra_files();
  torch::jit::Module m = torch::jit::load(dir.file("good.pt"), torch::kCPU, extra);
  {
    torch::NoGradGuard no_grad;
    m.attr("joint_b1").toTensor().add_(0.5f);
  }
  m.save(dir.file("edited.pt"), extra);
  EXPECT_NO_THROW(load_model_file(dir.file("edited.pt")));
  expect_check_error(dir.file("edited.pt"), "weights.bin tensor joint_b1 differs from the TorchScript module's");
}

// A file from before weights.bin (the module and its metadata only): the runtime says to
// re-export it in one line; the torch reader still reads it, and saving it again makes a file
// the runtime reads, equal to the original.
TEST(ModelFile, FilesWithoutPlainWeightsAreRefusedWithARemedy) {
  TempDir dir;
  const ModelBundle b = testing::random_gru_bundle(4, {9});
  save_model_file(dir.file("new.pt"), b);
  torch::jit::ExtraFilesMap extra = all_extra_files();
  torch::jit::Module m = torch::jit::load(dir.file("new.pt"), torch::kCPU, extra);
  extra.erase("weights.bin");
  json meta = json::parse(extra["metadata.json"]);
  meta.erase("weights");
  extra["metadata.json"] = meta.dump(2);
  m.save(dir.file("old.pt"), extra);
  expect_load_error(dir.file("old.pt"), "written by an older fingertrack");
  expect_load_error(dir.file("old.pt"), "re-export it");
  EXPECT_FALSE(model_file_has_plain_weights(dir.file("old.pt")));
  EXPECT_TRUE(model_file_has_plain_weights(dir.file("new.pt")));
  const ModelBundle old = load_model_file_torch(dir.file("old.pt"));
  expect_same_mlp(old.joint_net, b.joint_net);
  save_model_file(dir.file("upgraded.pt"), old);
  const ModelBundle up = check_model_file(dir.file("upgraded.pt"));
  EXPECT_EQ(std::get<GruNet>(up.marker_net).layers[0].W_hh, std::get<GruNet>(b.marker_net).layers[0].W_hh);
  EXPECT_EQ(up.marker_norm.input_std, b.marker_norm.input_std);
}

// The bytes of a file in memory read the same as the file; damage anywhere in the entries the
// runtime reads is an error naming the entry, never a crash.
TEST(ModelFile, LoadsFromMemoryAndRefusesDamagedBytes) {
  TempDir dir;
  const ModelBundle b = random_bundle(6, true);
  save_model_file(dir.file("m.pt"), b);
  const std::string bytes = core::read_text_file(dir.file("m.pt"));
  const ModelBundle l = load_model_bytes(bytes.data(), bytes.size(), "asset m.pt");
  expect_same_mlp(std::get<Mlp>(l.marker_net), std::get<Mlp>(b.marker_net));
  EXPECT_EQ(l.template_H, b.template_H);
  // Flip one byte inside weights.bin's data: its CRC-32 no longer matches.
  const size_t at = bytes.find("extra/weights.bin");
  ASSERT_NE(at, std::string::npos);
  std::string damaged = bytes;
  damaged[at + 200] = char(damaged[at + 200] ^ 0x40);
  expect_error([&] { load_model_bytes(damaged.data(), damaged.size(), "asset m.pt"); }, "asset m.pt",
               "is damaged (CRC-32");
  // Truncations: every prefix length class gives a one-line InputError.
  for (size_t n : {size_t(0), size_t(10), size_t(100), bytes.size() / 2, bytes.size() - 30, bytes.size() - 1}) {
    const std::string cut = bytes.substr(0, n);
    EXPECT_THROW(load_model_bytes(cut.data(), cut.size(), "cut"), core::InputError) << n;
  }
  expect_error([&] { load_model_bytes(nullptr, 0, "empty asset"); }, "empty asset",
               "not a TorchScript model file");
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
  EXPECT_THROW(save_model_file(dir.file("bad.pt"), b), core::InputError);
  EXPECT_FALSE(core::path_exists(dir.file("bad.pt")));
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

// ---- Recurrent (gru) marker nets -------------------------------------------------------

// The Eigen step over the rows of x from the zero state: [T, 3M] outputs, final state.
RowMatrixXf eigen_steps(const ModelBundle& b, const RowMatrixXf& x, Eigen::VectorXf* state) {
  Eigen::VectorXf s = Eigen::VectorXf::Zero(b.marker_state_size());
  std::vector<float> scratch(marker_net_scratch_size(b));
  RowMatrixXf y(x.rows(), 3 * b.num_markers());
  for (int t = 0; t < x.rows(); ++t)
    marker_net_step(b, x.row(t).data(), s.data(), y.row(t).data(), s.data(), scratch.data());
  if (state) *state = s;
  return y;
}

void expect_same_gru(const GruNet& a, const GruNet& b) {
  ASSERT_EQ(a.layers.size(), b.layers.size());
  for (size_t k = 0; k < a.layers.size(); ++k) {
    EXPECT_EQ(a.layers[k].W_ih, b.layers[k].W_ih) << "layer " << k;
    EXPECT_EQ(a.layers[k].W_hh, b.layers[k].W_hh) << "layer " << k;
    EXPECT_EQ(a.layers[k].b_ih, b.layers[k].b_ih) << "layer " << k;
    EXPECT_EQ(a.layers[k].b_hh, b.layers[k].b_hh) << "layer " << k;
  }
  expect_same_mlp(a.head, b.head);
}

std::string metadata_of(const std::string& path) {
  torch::jit::ExtraFilesMap extra{{"metadata.json", ""}};
  torch::jit::load(path, torch::kCPU, extra);
  return extra["metadata.json"];
}

TEST(ModelFile, GruRoundTripKeepsEverything) {
  TempDir dir;
  for (bool joints : {true, false}) {
    ModelBundle b = testing::random_gru_bundle(21, {12, 7});
    b.marker_options.time_since_seen_cap_s = 1.5f;
    if (!joints) {
      b.joint_net = Mlp();
      b.joint_norm = Normalization();
      b.joint_names.clear();
    }
    const std::string path = dir.file(joints ? "gru.pt" : "gru_markers.pt");
    save_model_file(path, b);
    const ModelBundle l = load_model_file(path);
    EXPECT_EQ(l.format_version, 2);
    EXPECT_EQ(l.marker_kind(), NetKind::kGru);
    expect_same_gru(std::get<GruNet>(l.marker_net), std::get<GruNet>(b.marker_net));
    EXPECT_EQ(l.marker_state_size(), 19);
    EXPECT_TRUE(l.marker_options.marker_input_mask);
    EXPECT_TRUE(l.marker_options.time_since_seen_inputs);
    EXPECT_EQ(l.marker_options.time_since_seen_cap_s, 1.5f);
    EXPECT_EQ(l.marker_norm.input_std, b.marker_norm.input_std);
    EXPECT_EQ(l.marker_norm.output_mean, b.marker_norm.output_mean);
    EXPECT_EQ(l.marker_norm.input_mean.size(), 0);
    EXPECT_EQ(l.has_joints(), joints);
    if (joints) expect_same_mlp(l.joint_net, b.joint_net);
    const std::string meta = metadata_of(path);
    EXPECT_NE(meta.find("\"marker_kind\": \"gru\""), std::string::npos) << meta;
    EXPECT_NE(meta.find("\"marker_contract\": \"step\""), std::string::npos) << meta;
    EXPECT_NE(meta.find("\"marker_state_size\": 19"), std::string::npos) << meta;
    EXPECT_NE(meta.find("\"time_since_seen_inputs\": true"), std::string::npos) << meta;
    // What `inspect` prints of it.
    const std::string text = l.describe();
    EXPECT_NE(text.find("(gru, contract step, state of 19 floats)"), std::string::npos) << text;
    EXPECT_NE(text.find("visibility mask + time since seen (cap 1.5 s)"), std::string::npos) << text;
    EXPECT_NE(text.find(joints ? "angles (rad)" : "none (marker-only model"), std::string::npos)
        << text;
  }
}

TEST(ModelFile, GruTorchScriptStepMatchesEigen) {
  TempDir dir;
  const ModelBundle b = testing::random_gru_bundle(8, {12, 7});
  const std::string path = dir.file("gru.pt");
  save_model_file(path, b);
  torch::jit::Module m = torch::jit::load(path);
  torch::NoGradGuard no_grad;
  const int T = 6, in = b.marker_net_inputs(), S = 19;
  const RowMatrixXf x = test_inputs(T, in);
  Eigen::VectorXf s_eig;
  const RowMatrixXf y_eig = eigen_steps(b, x, &s_eig);
  torch::Tensor s = m.get_method("initial_state")({int64_t(1)}).toTensor();
  ASSERT_EQ(s.size(1), S);
  float worst = 0.0f;
  for (int t = 0; t < T; ++t) {
    torch::Tensor xt = torch::from_blob(const_cast<float*>(x.row(t).data()), {1, in}).clone();
    auto r = m.get_method("step")({xt, s}).toTuple();
    const torch::Tensor y = r->elements()[0].toTensor().contiguous();
    s = r->elements()[1].toTensor();
    for (int i = 0; i < y.numel(); ++i)
      worst = std::max(worst, std::abs(y.data_ptr<float>()[i] - y_eig(t, i)));
  }
  EXPECT_LT(worst, 1e-5f);
  for (int i = 0; i < S; ++i) EXPECT_NEAR(s.contiguous().data_ptr<float>()[i], s_eig[i], 1e-5f);
  // The sequence method from the zero state, batch 2 (the second sample: the same frames).
  torch::Tensor seq = torch::from_blob(const_cast<float*>(x.data()), {1, T, in}).clone();
  const torch::Tensor ys = m.get_method("predict_sequence")({torch::cat({seq, seq}, 0)}).toTensor();
  ASSERT_EQ(ys.dim(), 3);
  EXPECT_EQ(ys.size(0), 2);
  EXPECT_EQ(ys.size(1), T);
  const RowMatrixXf y_seq = RowMatrixXf(Eigen::Map<const RowMatrixXf>(
      ys.select(0, 1).contiguous().data_ptr<float>(), T, 3 * b.num_markers()));
  EXPECT_LT((y_seq - y_eig).cwiseAbs().maxCoeff(), 1e-5f);
  const torch::Tensor q = m.forward({seq}).toTensor();
  EXPECT_EQ(q.sizes(), (std::vector<int64_t>{1, T, b.num_joints()}));
  // A state of the wrong size is a clear error, not a silent broadcast.
  const torch::Tensor x0 = torch::zeros({1, in});
  for (const torch::Tensor& bad : {torch::zeros({1, S + 1}), torch::zeros({2, S}), torch::zeros({S})}) {
    try {
      m.get_method("step")({x0, bad});
      ADD_FAILURE() << "step accepted a state of shape " << bad.sizes();
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find("the state must be [B, 19] (initial_state(B))"),
                std::string::npos)
          << e.what();
    }
  }
}

// Python runs a stateful export's `step` frame by frame (and `predict_sequence`) and must
// match the C++ runtime within 1e-5; a state of the wrong size is refused with a clear message.
void expect_python_steps_match(const ModelBundle& b, const std::string& kind) {
  TempDir dir;
  save_model_file(dir.file("model.pt"), b);
  const RowMatrixXf x = test_inputs(8, b.marker_net_inputs());
  write_rows(dir.file("x.txt"), x);
  write_rows(dir.file("y.txt"), eigen_steps(b, x, nullptr));
  const int S = b.marker_state_size();
  const std::string script = dir.file("check.py");
  std::ofstream(script) << R"(import json, sys, torch
d, kind, S = sys.argv[1], ")" << kind << R"(", )" << S << R"(
extra = {"metadata.json": ""}
m = torch.jit.load(d + "/model.pt", _extra_files=extra)
meta = json.loads(extra["metadata.json"])
assert meta["format_version"] == 2 and meta["marker_kind"] == kind, meta
assert meta["marker_contract"] == "step" and meta["marker_state_size"] == S, meta
assert m.marker_kind == kind and m.marker_state_size == S and m.time_since_seen_inputs
load = lambda n: torch.tensor([[float(v) for v in l.split()] for l in open(d + "/" + n)])
x, ey = load("x.txt"), load("y.txt")
diff = 0.0
with torch.no_grad():
    s = m.initial_state(1)
    for t in range(x.shape[0]):
        y, s = m.step(x[t:t + 1], s)
        diff = max(diff, float((y[0] - ey[t]).abs().max()))
    seq = float((m.predict_sequence(x.unsqueeze(0))[0] - ey).abs().max())
    try:
        m.step(x[0:1], torch.zeros(1, S + 1))
        raise SystemExit("step accepted a state of %d floats" % (S + 1))
    except Exception as e:
        assert "the state must be [B, %d]" % S in str(e), str(e)
print("max_diff %.3g %.3g" % (diff, seq))
)";
  std::string out;
  ASSERT_EQ(run_python(script, dir.path(), &out), 0) << out;
  double ds = 1, dq = 1;
  ASSERT_EQ(std::sscanf(out.c_str() + out.find("max_diff"), "max_diff %lf %lf", &ds, &dq), 2) << out;
  EXPECT_LT(ds, 1e-5) << kind << ": " << out;
  EXPECT_LT(dq, 1e-5) << kind << ": " << out;
}

TEST(ModelFile, PythonStepsTheGruExport) {
  expect_python_steps_match(testing::random_gru_bundle(9, {12}), "gru");
  // A head that also sees the inputs: the file says so, loads (its TorchScript step is checked
  // against Eigen at load) and Python steps it the same.
  ModelBundle b = testing::random_gru_bundle(9, {12});
  b.marker_net = testing::random_gru(b.marker_net_inputs(), {12}, {7, 3 * b.num_markers()}, 11,
                                         0.8f, true);
  TempDir dir;
  save_model_file(dir.file("sees.pt"), b);
  const ModelBundle l = load_model_file(dir.file("sees.pt"));
  EXPECT_TRUE(std::get<GruNet>(l.marker_net).head_sees_inputs);
  EXPECT_EQ(std::get<GruNet>(l.marker_net).head.inputs(), 12 + b.marker_net_inputs());
  EXPECT_NE(l.describe_marker_net().find("+in"), std::string::npos) << l.describe_marker_net();
  expect_python_steps_match(b, "gru");
}

TEST(ModelFile, Version1FilesStillLoad) {
  TempDir dir;
  ModelBundle b = random_bundle(4, true);
  b.format_version = 1;
  const std::string path = dir.file("v1.pt");
  save_model_file(path, b);
  // The version-1 layout: none of the version-2 fields.
  const std::string meta = metadata_of(path);
  EXPECT_NE(meta.find("\"format_version\": 1"), std::string::npos) << meta;
  for (const char* v2 : {"marker_kind", "marker_contract", "marker_state_size", "time_since_seen"})
    EXPECT_EQ(meta.find(v2), std::string::npos) << v2;
  const ModelBundle l = load_model_file(path);
  EXPECT_EQ(l.format_version, 1);
  EXPECT_EQ(l.marker_kind(), NetKind::kMlp);
  EXPECT_FALSE(l.marker_options.time_since_seen_inputs);
  expect_same_mlp(std::get<Mlp>(l.marker_net), std::get<Mlp>(b.marker_net));
  const RowMatrixXf x = test_inputs(4, l.marker_net_inputs());
  EXPECT_LT((ScriptModel(path).predict_markers(x) - eigen_rows(std::get<Mlp>(b.marker_net), b.marker_norm, x))
                .cwiseAbs()
                .maxCoeff(),
            2e-6f);
  // ... and tracks: the template with a hidden marker, the marker net predicting the template.
  ModelBundle t = testing::template_predictor_bundle();
  t.format_version = 1;
  save_model_file(dir.file("v1_template.pt"), t);
  Tracker tr(dir.file("v1_template.pt"));
  EXPECT_EQ(tr.bundle().format_version, 1);
  std::vector<float> p(t.template_H.data(), t.template_H.data() + 3 * t.num_markers());
  std::vector<uint8_t> vis(t.num_markers(), 1);
  for (int i = 0; i < 3; ++i) {
    vis[5] = i > 0 ? 0 : 1;
    const TrackerFrame& f = tr.update(0.01 * i, p.data(), vis.data(), t.num_markers());
    ASSERT_EQ(f.status, TrackStatus::kTracked) << i;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(f.p_W[15 + k], t.template_H(k, 5), 1e-5f) << i;
  }
  // A gru net cannot be written as version 1.
  ModelBundle g = testing::random_gru_bundle(3);
  g.format_version = 1;
  EXPECT_NE(testing::error_of([&] { save_model_file(dir.file("g1.pt"), g); })
                .find("model format version 1 holds an mlp marker net"),
            std::string::npos);
  EXPECT_FALSE(core::path_exists(dir.file("g1.pt")));
}

TEST(ModelFile, UnknownKindsAndWrongStateSizesAreOneLineErrors) {
  TempDir dir;
  auto edited = [&](const std::string& name, const std::string& from, const std::string& to) {
    return with_metadata(dir, name, [&](std::string& s) { replace(s, from, to); }, true);
  };
  expect_load_error(edited("kind.pt", "\"marker_kind\": \"gru\"", "\"marker_kind\": \"lstm\""),
                    "network kind \"lstm\" is not known (known: \"mlp\", \"gru\", \"tcn\")");
  expect_load_error(edited("state.pt", "\"marker_state_size\": 12", "\"marker_state_size\": 13"),
                    "metadata.json marker_state_size is 13 but the gru marker net's state has 12 floats");
  expect_load_error(edited("contract.pt", "\"marker_contract\": \"step\"",
                           "\"marker_contract\": \"stateless\""),
                    "marker_contract \"stateless\" does not match marker_kind \"gru\"");
  expect_load_error(edited("hidden.pt", "\"hidden\": 12", "\"hidden\": 16"),
                    "marker_net layer 0 hidden size 16 differs from its weights (12)");
  // An mlp file claiming to be a gru: its parameters are not there.
  expect_load_error(with_metadata(dir, "mlp_as_gru.pt",
                                  [](std::string& s) {
                                    replace(s, "\"marker_kind\": \"mlp\"", "\"marker_kind\": \"gru\"");
                                    replace(s, "\"marker_contract\": \"stateless\"",
                                            "\"marker_contract\": \"step\"");
                                  }),
                    "metadata.json has no 'layers'");
  // One line each.
  try {
    load_model_file(edited("kind2.pt", "\"marker_kind\": \"gru\"", "\"marker_kind\": \"tcn\""));
    ADD_FAILURE();
  } catch (const core::InputError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
}

void expect_same_tcn(const TcnNet& a, const TcnNet& b) {
  ASSERT_EQ(a.layers.size(), b.layers.size());
  for (size_t k = 0; k < a.layers.size(); ++k) {
    EXPECT_EQ(a.layers[k].W, b.layers[k].W) << "layer " << k;
    EXPECT_EQ(a.layers[k].b, b.layers[k].b) << "layer " << k;
    EXPECT_EQ(a.layers[k].kernel, b.layers[k].kernel) << "layer " << k;
    EXPECT_EQ(a.layers[k].dilation, b.layers[k].dilation) << "layer " << k;
    EXPECT_EQ(a.layers[k].activation, b.layers[k].activation) << "layer " << k;
  }
  expect_same_mlp(a.head, b.head);
}

// Round trip, then the file's TorchScript step / predict_sequence / forward against the Eigen
// step over more frames than the receptive field (kernel 2, the trainer's, and 3).
TEST(ModelFile, TcnRoundTripAndTorchScriptStepMatchEigen) {
  TempDir dir;
  for (int kernel : {2, 3}) {
    ModelBundle b = testing::random_tcn_bundle(21, {12, 7, 9}, kernel);
    std::get<TcnNet>(b.marker_net).head = testing::random_mlp({9, 6, 15}, 5);
    b.marker_options.time_since_seen_cap_s = 1.5f;
    const std::string path = dir.file("tcn" + std::to_string(kernel) + ".pt");
    save_model_file(path, b);
    const ModelBundle l = load_model_file(path);
    EXPECT_EQ(l.format_version, 2);
    EXPECT_EQ(l.marker_kind(), NetKind::kTcn);
    expect_same_tcn(std::get<TcnNet>(l.marker_net), std::get<TcnNet>(b.marker_net));
    const int S = (kernel - 1) * (25 + 2 * 12 + 4 * 7);
    EXPECT_EQ(l.marker_state_size(), S);
    EXPECT_EQ(l.marker_options.time_since_seen_cap_s, 1.5f);
    EXPECT_EQ(l.marker_norm.input_std, b.marker_norm.input_std);
    expect_same_mlp(l.joint_net, b.joint_net);
    const std::string meta = metadata_of(path);
    EXPECT_NE(meta.find("\"marker_kind\": \"tcn\""), std::string::npos) << meta;
    EXPECT_NE(meta.find("\"marker_contract\": \"step\""), std::string::npos) << meta;
    EXPECT_NE(meta.find("\"marker_state_size\": " + std::to_string(S)), std::string::npos) << meta;
    EXPECT_NE(meta.find("\"receptive_field_frames\": " + std::to_string(1 + 7 * (kernel - 1))),
              std::string::npos) << meta;

    torch::jit::Module m = torch::jit::load(path);
    torch::NoGradGuard no_grad;
    const int T = 3 + 7 * (kernel - 1), in = b.marker_net_inputs();
    const RowMatrixXf x = test_inputs(T, in);
    Eigen::VectorXf s_eig;
    const RowMatrixXf y_eig = eigen_steps(b, x, &s_eig);
    torch::Tensor s = m.get_method("initial_state")({int64_t(1)}).toTensor();
    ASSERT_EQ(s.size(1), S);
    float worst = 0.0f;
    for (int t = 0; t < T; ++t) {
      torch::Tensor xt = torch::from_blob(const_cast<float*>(x.row(t).data()), {1, in}).clone();
      auto r = m.get_method("step")({xt, s}).toTuple();
      const torch::Tensor y = r->elements()[0].toTensor().contiguous();
      s = r->elements()[1].toTensor();
      for (int i = 0; i < y.numel(); ++i)
        worst = std::max(worst, std::abs(y.data_ptr<float>()[i] - y_eig(t, i)));
    }
    EXPECT_LT(worst, 1e-5f) << "kernel " << kernel;
    ASSERT_EQ(s.numel(), S);
    for (int i = 0; i < S; ++i) EXPECT_NEAR(s.contiguous().data_ptr<float>()[i], s_eig[i], 1e-5f);
    // The history matters: from the zero state, the last frame alone differs (by 7e-4 m for
    // kernel 2, ten times the tolerance above and more).
    const RowMatrixXf last = eigen_steps(b, x.bottomRows(1), nullptr);
    EXPECT_GT((last.row(0) - y_eig.row(T - 1)).cwiseAbs().maxCoeff(), 1e-4f);
    torch::Tensor seq = torch::from_blob(const_cast<float*>(x.data()), {1, T, in}).clone();
    const torch::Tensor ys = m.get_method("predict_sequence")({torch::cat({seq, seq}, 0)}).toTensor();
    ASSERT_EQ(ys.dim(), 3);
    EXPECT_EQ(ys.size(0), 2);
    const RowMatrixXf y_seq = RowMatrixXf(Eigen::Map<const RowMatrixXf>(
        ys.select(0, 1).contiguous().data_ptr<float>(), T, 3 * b.num_markers()));
    EXPECT_LT((y_seq - y_eig).cwiseAbs().maxCoeff(), 1e-5f);
    EXPECT_EQ(m.forward({seq}).toTensor().sizes(), (std::vector<int64_t>{1, T, b.num_joints()}));
    try {
      m.get_method("step")({torch::zeros({1, in}), torch::zeros({1, S + 1})});
      ADD_FAILURE() << "step accepted a state of " << S + 1;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find("the state must be [B, " + std::to_string(S) + "]"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(ModelFile, TcnMetadataThatDisagreesIsAOneLineError) {
  TempDir dir;
  const std::string src = dir.file("tcn.pt");
  save_model_file(src, testing::random_tcn_bundle(2, {12, 10}));
  auto edited = [&](const std::string& name, const std::string& from, const std::string& to) {
    torch::jit::ExtraFilesMap extra = all_extra_files();
    torch::jit::Module m = torch::jit::load(src, torch::kCPU, extra);
    replace(extra["metadata.json"], from, to);
    const std::string out = dir.file(name);
    m.save(out, extra);
    return out;
  };
  expect_load_error(edited("channels.pt", "\"channels\": 10", "\"channels\": 11"),
                    "marker_net layer 1 channels 11 differs from its weights (10)");
  expect_load_error(edited("dilation.pt", "\"dilation\": 2", "\"dilation\": 3"),
                    "marker_state_size is 49 but the tcn marker net's state has 61 floats");
  // Same state size, other taps: only the method check can tell.
  expect_check_error(edited("act.pt", "\"activation\": \"relu\"", "\"activation\": \"linear\""),
                     "disagrees with the weights and activations");
}

TEST(ModelFile, PythonStepsTheTcnExport) {
  expect_python_steps_match(testing::random_tcn_bundle(9, {12, 8}), "tcn");
}

}  // namespace
}  // namespace fingertrack::runtime
