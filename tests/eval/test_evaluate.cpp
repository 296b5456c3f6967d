// The whole evaluation on a small synthetic dataset of the reference layout, the reference
// .bin models checked against a forward pass written here, and bad inputs.
#include "fingertrack/eval/evaluate.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "eval_test_data.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/units.h"
#include "fingertrack/eval/report.h"
#include "fingertrack/runtime/reference_model.h"

namespace fingertrack::eval {
namespace {

namespace fs = std::filesystem;

// ---- The reference .bin files read with plain loops, independently of the runtime.
struct PlainLayer {
  int activation = 0, in = 0, out = 0;
  std::vector<float> W, b;  // W[i * out + o]
};

std::vector<PlainLayer> read_bin(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  EXPECT_TRUE(f) << path;
  auto i32 = [&] {
    int32_t v = 0;
    EXPECT_EQ(std::fread(&v, 4, 1, f), 1u);
    return int(v);
  };
  const int n_layers = i32();
  std::vector<PlainLayer> layers(static_cast<size_t>(n_layers));
  for (auto& l : layers) {
    EXPECT_EQ(i32(), 0) << "dense";
    l.activation = i32();
    l.in = i32();  // the weight's shape [in, out], then its data row-major
    l.out = i32();
    l.W.resize(size_t(l.in) * l.out);
    EXPECT_EQ(std::fread(l.W.data(), 4, l.W.size(), f), l.W.size());
    EXPECT_EQ(i32(), l.out);
    l.b.resize(size_t(l.out));
    EXPECT_EQ(std::fread(l.b.data(), 4, l.b.size(), f), l.b.size());
  }
  std::fclose(f);
  return layers;
}

std::vector<double> plain_forward(const std::vector<PlainLayer>& layers, std::vector<double> x) {
  for (const auto& l : layers) {
    std::vector<double> y(size_t(l.out));
    for (int o = 0; o < l.out; ++o) {
      double s = l.b[size_t(o)];
      for (int i = 0; i < l.in; ++i) s += x[size_t(i)] * double(l.W[size_t(i) * l.out + o]);
      y[size_t(o)] = l.activation == 0 ? std::max(0.0, s) : s;
    }
    x = y;
  }
  return x;
}

TEST(ReferenceModels, LoaderMatchesAPlainForwardPass) {
  const std::string dir = fingertrack::testing::shared_data("pavllo2018");
  std::vector<std::string> notes;
  const runtime::ModelBundle b = load_reference_bundle(dir, "", &notes);
  for (const std::string which : {"marker", "joint"}) {
    const auto plain = read_bin(dir + "/" + which + "_model.bin");
    const runtime::Mlp& net = which == "marker" ? std::get<runtime::Mlp>(b.marker_net) : b.joint_net;
    const runtime::Normalization& norm = which == "marker" ? b.marker_norm : b.joint_norm;
    ASSERT_EQ(net.layers.size(), plain.size()) << which;
    EXPECT_EQ(net.describe(), which == "marker" ? "27-200-150-200-27" : "27-200-200-200-26");
    Eigen::VectorXf x(27);
    for (int i = 0; i < 27; ++i) x[i] = 0.05f * std::sin(1.7f * i) * (i % 5 == 0 ? 0.0f : 1.0f);
    const Eigen::VectorXf y = runtime::mlp_forward(net, norm, x);
    std::vector<double> xd(x.data(), x.data() + 27);
    const std::vector<double> yp = plain_forward(plain, xd);
    ASSERT_EQ(int(yp.size()), int(y.size()));
    // The joint model's outputs are angle / 180 deg: the bundle returns radians, and
    // right-handed ones (Unity's angles about y and z negated).
    for (size_t o = 0; o < yp.size(); ++o) {
      double scale = 1.0;
      if (which == "joint") {
        const char axis = b.joint_names[o].back();
        scale = (axis == 'x' ? 1.0 : -1.0) * core::kPi;
      }
      EXPECT_NEAR(y[Eigen::Index(o)], yp[o] * scale, 2e-5 * std::max(1.0, std::abs(yp[o] * scale)))
          << which << " output " << o;
    }
  }
}

// eval reads a reference folder itself and hands every other path to the loader its caller
// gives (the CLI: run folders too); without one, model files only.
TEST(ReferenceModels, AnyModelPathGoesToTheGivenLoaderUnlessAReferenceFolder) {
  const std::string ref = fingertrack::testing::shared_data("pavllo2018");
  fingertrack::testing::TempDir dir;
  std::vector<std::string> asked;
  const ModelLoader loader = [&](const std::string& p) {
    asked.push_back(p);
    return load_reference_bundle(ref, "", nullptr);
  };
  std::string kind;
  std::vector<std::string> notes;
  const runtime::ModelBundle r = load_any_model(ref, loader, "", &kind, &notes);
  EXPECT_EQ(kind, "reference pretrained .bin models");
  EXPECT_TRUE(asked.empty());
  EXPECT_EQ(std::get<runtime::Mlp>(r.marker_net).describe(), "27-200-150-200-27");
  load_any_model(dir.path(), loader, "", &kind, &notes);
  EXPECT_EQ(kind, "training run");
  EXPECT_EQ(asked, std::vector<std::string>{dir.path()});
  core::write_text_file_atomic(dir.file("m.pt"), "not a model");
  EXPECT_THROW(load_any_model(dir.file("m.pt"), nullptr, "", &kind, &notes), core::InputError);  // load_model_file's
  EXPECT_EQ(kind, "model file");
  EXPECT_THROW(load_any_model(dir.path(), nullptr, "", nullptr, &notes), core::InputError);
  EXPECT_NE(fingertrack::testing::error_of([&] { load_any_model(dir.file("gone"), loader, "", nullptr, &notes); })
                .find("no such model file or run directory"),
            std::string::npos);
  EXPECT_EQ(asked.size(), 1u);
}

void expect_input_error(const EvaluateOptions& o, const std::string& needle);

// ---- End to end.
class EvaluateTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // Train: complete. Test: one recorded gap of marker 4 (for the recorded scenario).
    io::Session train = testdata::make_session("S1_01", "S1", 600, 60.0, 0.3);
    io::Session test = testdata::make_session(
        "S2_01", "S2", 600, 60.0, [](int64_t t, int m) { return m == 4 && t >= 100 && t < 160; },
        1.1);
    manifest_ = testdata::write_dataset(dir_.path(), {train, test}, {"train", "test"});
  }
  EvaluateOptions options(const std::string& out) const {
    EvaluateOptions o;
    o.model = fingertrack::testing::shared_data("pavllo2018");
    o.dataset = manifest_;
    o.out_dir = out;
    o.quiet = true;
    o.ik_calibrate = false;
    return o;
  }
  fingertrack::testing::TempDir dir_;
  std::string manifest_;
};

TEST_F(EvaluateTest, WritesTheReportWithEveryMethod) {
  fingertrack::testing::TempDir out;
  EvaluateOptions o = options(out.path() + "/report");
  o.scenarios = {"none", "temporal-0-3s", "recorded"};
  const EvaluationSummary s = run_evaluation(o);
  EXPECT_EQ(s.sessions, (std::vector<std::string>{"S2_01"}));
  EXPECT_EQ(s.frames, 600);
  EXPECT_EQ(s.complete_frames, 540);
  EXPECT_EQ(s.model_source, "reference pretrained .bin models");
  std::set<std::string> methods;
  for (const auto& r : s.results) methods.insert(r.scenario + " | " + r.method);
  for (const std::string m :
       {"none | model (tracker)", "none | model (tracker, no finger post-processing)",
        "temporal-0-3s | model (tracker)", "temporal-0-3s | last-known-position",
        "temporal-0-3s | moving-average-velocity (20 frames)",
        "temporal-0-3s | affine-combination", "temporal-0-3s | markers-only-ik",
        "none | markers-only-ik",
        "recorded | last-known-position"})
    EXPECT_TRUE(methods.count(m)) << m;
  bool pca = false;
  for (const auto& r : s.results) pca = pca || r.method.rfind("pca-gap-filler (rank", 0) == 0;
  EXPECT_TRUE(pca);
  // One recorded gap of 60 frames: replayed for 10000 hidden samples, at most 64 times, each
  // replay's gap (shifted 150..450 frames) on complete frames (a hold has nothing to hold
  // where it starts at frame 0).
  ASSERT_EQ(s.datasets.size(), 1u);
  EXPECT_EQ(s.datasets[0].recorded_gaps, 1);
  EXPECT_EQ(s.datasets[0].recorded_samples, 60);
  EXPECT_EQ(s.datasets[0].recorded_shifts, 64);
  for (const auto& r : s.results)
    if (r.scenario == "recorded" && r.method == "last-known-position") {
      EXPECT_EQ(r.frames, 64 * 600);
      EXPECT_EQ(r.occluded.count() + r.unpredicted_markers, 64 * 60);  // none at frame 0
    }
  for (const auto& r : s.results) {
    if (r.scenario == "temporal-0-3s" && r.has_markers) {
      EXPECT_GT(r.occluded.count(), 100) << r.method;
      EXPECT_TRUE(std::isfinite(r.occluded.euclidean().rmse)) << r.method;
    }
    if (r.method == "markers-only-ik") {
      ASSERT_TRUE(r.joints.has_value());
      EXPECT_GT(r.joints->count(), 500 * 26) << r.scenario;
      EXPECT_TRUE(std::isfinite(r.joints->breakdown().overall.rmse)) << r.scenario;
      // 9 markers for 26 angles: underdetermined, but with every marker seen and the model
      // that made the data it must stay well below the joint ranges.
      if (r.scenario == "none") {
        EXPECT_LT(r.joints->breakdown().overall.rmse, 20.0);
      }
    }
  }
  for (const char* f : {"report.json", "report.md", "markers.csv", "joints.csv", "cdf.csv",
                        "time_since_occlusion.csv", "markers_per_marker.csv"})
    EXPECT_TRUE(fs::exists(out.path() + "/report/" + f)) << f;
  const auto j = nlohmann::json::parse(core::read_text_file(out.path() + "/report/report.json"));
  EXPECT_EQ(j["seed"], 1);
  EXPECT_EQ(j["datasets"][0]["recorded_shifts"], 64);
  EXPECT_EQ(j["results"][0]["dataset"], manifest_);
  EXPECT_DOUBLE_EQ(j["paper"]["joint_rmse_deg"].get<double>(), 5.55);
  const std::string md = core::read_text_file(out.path() + "/report/report.md");
  EXPECT_NE(md.find("12.88"), std::string::npos);
  EXPECT_NE(md.find("each session replayed 64 times"), std::string::npos);
  EXPECT_NE(md.find("last-known-position"), std::string::npos);
}

// A marker-only model (no joint net): its rows score markers only; the joint baselines stay.
TEST_F(EvaluateTest, MarkerOnlyModelScoresMarkersOnly) {
  fingertrack::testing::TempDir out;
  runtime::ModelBundle b = load_reference_bundle(fingertrack::testing::shared_data("pavllo2018"), "", nullptr);
  b.joint_net = runtime::Mlp();
  b.joint_norm = runtime::Normalization();
  b.joint_names.clear();
  runtime::save_model_file(out.path() + "/markers.pt", b);
  EvaluateOptions o = options(out.path() + "/report");
  o.model = out.path() + "/markers.pt";
  o.scenarios = {"none", "temporal-0-3s"};
  const EvaluationSummary s = run_evaluation(o);
  bool model_rows = false, ik_joints = false;
  for (const auto& r : s.results) {
    EXPECT_NE(r.method, "model (tracker, no finger post-processing)");
    if (r.method.rfind("model (tracker", 0) == 0) {
      model_rows = true;
      EXPECT_FALSE(r.joints.has_value()) << r.method;
      EXPECT_TRUE(r.has_markers) << r.method;
      if (r.scenario == "temporal-0-3s") {
        EXPECT_TRUE(std::isfinite(r.occluded.euclidean().rmse));
      }
    }
    ik_joints = ik_joints || (r.method == "markers-only-ik" && r.joints.has_value());
  }
  EXPECT_TRUE(model_rows);
  EXPECT_TRUE(ik_joints);
  bool note = false;
  for (const auto& n : s.notes) note = note || n.find("marker-only") != std::string::npos;
  EXPECT_TRUE(note);
  EXPECT_TRUE(fs::exists(out.path() + "/report/report.md"));
}

// --compare: each model gets its rows on the same masks, named by its run folder or file; the
// same net compared with itself scores the same, and the headline rows carry their model's
// number.
TEST_F(EvaluateTest, CompareScoresEveryModelOnTheSameMasks) {
  fingertrack::testing::TempDir out;
  EvaluateOptions o = options(out.path() + "/report");
  o.compare = {o.model};
  o.scenarios = {"per-frame-k2", "temporal-0-3s"};
  o.ik = false;
  o.figures = false;
  const EvaluationSummary s = run_evaluation(o);
  for (const std::string scenario : {"per-frame-k2", "temporal-0-3s"}) {
    const MethodResult *first = nullptr, *second = nullptr;
    bool second_raw = false;
    for (const auto& r : s.results) {
      if (r.scenario != scenario) continue;
      if (r.model == 1) first = &r;
      if (r.model == 2) second = &r;
      second_raw = second_raw || (r.method == "pavllo2018 (mlp, tracker, no temporal offsets)" &&
                                  r.model == 0 && r.run == 2);
    }
    ASSERT_TRUE(first && second) << scenario;
    EXPECT_EQ(first->method, "model (tracker)");
    EXPECT_EQ(second->method, "pavllo2018 (mlp, tracker)");
    EXPECT_EQ(first->run, 1);
    EXPECT_EQ(second->run, 2);
    EXPECT_TRUE(second_raw) << scenario;
    ASSERT_GT(first->occluded.count(), 100) << scenario;
    EXPECT_EQ(first->occluded.count(), second->occluded.count()) << scenario;
    EXPECT_NEAR(first->occluded.euclidean().rmse, second->occluded.euclidean().rmse, 1e-9)
        << scenario;
    ASSERT_TRUE(first->joints && second->joints);
    EXPECT_NEAR(first->joints->breakdown().overall.rmse, second->joints->breakdown().overall.rmse,
                1e-9)
        << scenario;
  }
}

TEST(Evaluate, CompareRowsAreNamedByTheirRun) {
  EXPECT_EQ(compare_label("runs/gru"), "gru");
  EXPECT_EQ(compare_label("runs/gru/"), "gru");
  EXPECT_EQ(compare_label("/models/ref.pt"), "ref.pt");
  EXPECT_EQ(compare_label("gru"), "gru");
}

// Every method scored on the samples all of them predicted: the counts say how many.
TEST_F(EvaluateTest, BaselinesAreAlsoScoredOnTheCommonSamples) {
  fingertrack::testing::TempDir out;
  EvaluateOptions o = options(out.path() + "/report");
  o.scenarios = {"temporal-0-3s"};
  o.ik = false;
  o.figures = false;
  const EvaluationSummary s = run_evaluation(o);
  int64_t common = -1;
  for (const auto& r : s.results) {
    if (!r.has_markers) continue;
    SCOPED_TRACE(r.method);
    EXPECT_EQ(r.common_of, r.occluded.count() + r.unpredicted_markers);
    EXPECT_LE(r.common.count(), r.occluded.count());
    if (common < 0) common = r.common.count();
    EXPECT_EQ(r.common.count(), common);  // one set for every method
  }
  EXPECT_GT(common, 100);
  const std::string md = core::read_text_file(out.path() + "/report/report.md");
  EXPECT_NE(md.find("Common sample set: " + std::to_string(common) + " of the "), std::string::npos) << md;
  EXPECT_NE(md.find("common samples, `temporal-0-3s`"), std::string::npos);
  EXPECT_NE(core::read_text_file(out.path() + "/report/markers.csv").find(",temporal-0-3s,affine-combination,common,euclidean," +
                                                                    std::to_string(common) + ","),
            std::string::npos);
  // Each scenario that ran is defined in the report.
  EXPECT_NE(md.find("## Scenarios"), std::string::npos);
  EXPECT_NE(md.find("| `temporal-0-3s` | each marker on its own"), std::string::npos) << md;
  const auto j = nlohmann::json::parse(core::read_text_file(out.path() + "/report/report.json"));
  EXPECT_EQ(j["scenario_definitions"][0]["name"], "temporal-0-3s");
  EXPECT_EQ(j["results"][0]["markers"]["common"]["euclidean"]["count"], common);
}

// Shifted sets: the same methods on each, and rows "in distribution" vs "shifted" (per set
// and pooled) in report.md, shift.csv and report.json.
TEST_F(EvaluateTest, ShiftedSetsAreComparedWithTheInDistributionSplit) {
  fingertrack::testing::TempDir a, b, out;
  // Faster, other-phase motion; both test only.
  const std::string sa = testdata::write_dataset(
      a.path(), {testdata::make_session("S7_01", "S7", 300, 60.0, 2.3)}, {"test"});
  const std::string sb = testdata::write_dataset(
      b.path(), {testdata::make_session("S8_01", "S8", 400, 60.0, 4.1)}, {"test"});
  EvaluateOptions o = options(out.path() + "/report");
  o.shifted = {sa, b.path()};
  o.scenarios = {"none", "temporal-0-3s"};
  o.ik = false;
  o.figures = false;
  const EvaluationSummary s = run_evaluation(o);
  ASSERT_EQ(s.datasets.size(), 3u);
  EXPECT_FALSE(s.datasets[0].shifted);
  EXPECT_TRUE(s.datasets[1].shifted && s.datasets[2].shifted);
  EXPECT_EQ(s.datasets[1].frames, 300);
  EXPECT_EQ(s.datasets[2].name, fs::path(b.path()).filename().string());
  EXPECT_EQ(s.frames, 600);  // the in-distribution split's
  // The same rows on every dataset.
  std::map<int, std::vector<std::string>> rows;
  for (const auto& r : s.results) rows[r.dataset].push_back(r.scenario + " | " + r.method);
  EXPECT_EQ(rows[0], rows[1]);
  EXPECT_EQ(rows[0], rows[2]);
  // Pooled over the shifted sets: every sample once.
  const std::vector<ShiftRow> shift = shift_rows(s);
  for (const std::string quantity : {"hidden_markers_cm", "joints_deg"}) {
    SCOPED_TRACE(quantity);
    std::vector<const ShiftRow*> got;
    for (const ShiftRow& r : shift)
      if (r.scenario == (quantity == "joints_deg" ? "none" : "temporal-0-3s") && r.method == "model (tracker)" &&
          r.quantity == quantity)
        got.push_back(&r);
    ASSERT_EQ(got.size(), 4u);
    EXPECT_EQ(got[0]->role, "in_distribution");
    EXPECT_EQ(got[1]->role, "shifted");
    EXPECT_EQ(got[2]->data, s.datasets[2].name);
    EXPECT_EQ(got[3]->role, "shifted_pooled");
    EXPECT_GT(got[1]->count, 0);
    EXPECT_EQ(got[3]->count, got[1]->count + got[2]->count);
    const double pooled = std::sqrt((got[1]->count * got[1]->rmse * got[1]->rmse +
                                     got[2]->count * got[2]->rmse * got[2]->rmse) /
                                    double(got[1]->count + got[2]->count));
    EXPECT_NEAR(got[3]->rmse, pooled, 1e-6);
    EXPECT_NE(got[1]->rmse, got[0]->rmse);
  }
  const std::string md = core::read_text_file(out.path() + "/report/report.md");
  EXPECT_NE(md.find("## In distribution vs shifted"), std::string::npos);
  EXPECT_NE(md.find("| shifted: " + s.datasets[1].name + " |"), std::string::npos) << md;
  EXPECT_NE(md.find("| shifted, pooled / in distribution |"), std::string::npos);
  EXPECT_NE(md.find("`none`, joints, RMSE (deg)"), std::string::npos);
  EXPECT_EQ(md.find("`none`, hidden markers"), std::string::npos);  // nothing hidden there
  const std::string csv = core::read_text_file(out.path() + "/report/shift.csv");
  EXPECT_NE(csv.find(",temporal-0-3s,model (tracker),hidden_markers_cm,shifted_pooled,\"shifted, pooled\","),
            std::string::npos) << csv;
  EXPECT_NE(core::read_text_file(out.path() + "/report/markers.csv").find(sa + ",") , std::string::npos);
  const auto j = nlohmann::json::parse(core::read_text_file(out.path() + "/report/report.json"));
  EXPECT_EQ(j["datasets"][1]["role"], "shifted");
  EXPECT_EQ(j["shift"].size(), shift.size());
  // Two sets in folders of one name are told apart by their paths.
  {
    fingertrack::testing::TempDir t;
    for (const char* sub : {"x/set", "y/set"}) {
      fs::create_directories(t.file(sub));
      testdata::write_dataset(t.file(sub), {testdata::make_session("S6_01", "S6", 120, 60.0, 0.5)}, {"test"});
    }
    EvaluateOptions n = options(out.path() + "/names");
    n.shifted = {t.file("x/set"), t.file("y/set")};
    n.scenarios = {"none"};
    n.ik = false;
    n.figures = false;
    const EvaluationSummary ns = run_evaluation(n);
    EXPECT_EQ(ns.datasets[1].name, t.file("x/set"));
    EXPECT_EQ(ns.datasets[2].name, t.file("y/set"));
    EXPECT_EQ(ns.datasets[0].name, s.datasets[0].name);
  }
  // A shifted set of another layout is refused before anything is written.
  fingertrack::testing::TempDir c;
  io::Session other = testdata::make_session("S9_01", "S9", 50);
  other.marker_names[4] = "LBAF_renamed";
  o.shifted = {testdata::write_dataset(c.path(), {other}, {"test"})};
  o.out_dir = out.path() + "/other";
  expect_input_error(o, "marker layout differs from --dataset");
  EXPECT_FALSE(fs::exists(out.path() + "/other"));
}

TEST_F(EvaluateTest, SameSeedSameFigures) {
  fingertrack::testing::TempDir out;
  EvaluateOptions o = options(out.path() + "/a");
  o.scenarios = {"reference-mix"};
  o.ik = false;
  o.figures = false;
  run_evaluation(o);
  o.out_dir = out.path() + "/b";
  run_evaluation(o);
  EXPECT_EQ(core::read_text_file(out.path() + "/a/markers.csv"), core::read_text_file(out.path() + "/b/markers.csv"));
  o.out_dir = out.path() + "/c";
  o.seed = 2;
  run_evaluation(o);
  EXPECT_NE(core::read_text_file(out.path() + "/a/markers.csv"), core::read_text_file(out.path() + "/c/markers.csv"));
}

void expect_input_error(const EvaluateOptions& o, const std::string& needle) {
  try {
    run_evaluation(o);
    ADD_FAILURE() << "no error; expected one containing: " << needle;
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST_F(EvaluateTest, BadInputsAreClearErrors) {
  fingertrack::testing::TempDir out;
  EvaluateOptions o = options(out.path() + "/r");
  o.scenarios = {"sometimes"};
  expect_input_error(o, "unknown scenario 'sometimes'; valid: none, per-frame-k0");

  // A non-empty output folder is refused and left as it was.
  fs::create_directories(out.path() + "/r");
  core::write_text_file_atomic(out.path() + "/r/keep.txt", "mine");
  o.scenarios = {"none"};
  expect_input_error(o, "holds other files");
  EXPECT_EQ(core::read_text_file(out.path() + "/r/keep.txt"), "mine");
  EXPECT_FALSE(fs::exists(out.path() + "/r/report.json"));

  // More markers kept visible than the model aligns on: refused, before any work.
  {
    EvaluateOptions r = options(out.path() + "/minvis");
    r.scenario.min_visible = 10;  // the reference model aligns on all of its 9 markers
    expect_input_error(r, "--min-visible: 10 alignment-capable markers must stay visible, but the model has 9 (it aligns");
    EXPECT_FALSE(fs::exists(out.path() + "/minvis"));
  }
  // Recorded scenario asked for on a dataset without recorded occlusions.
  {
    fingertrack::testing::TempDir d;
    const std::string m = testdata::write_dataset(
        d.path(), {testdata::make_session("S3_01", "S3", 100)}, {"test"});
    EvaluateOptions r = options(out.path() + "/rec");
    r.dataset = m;
    r.scenarios = {"recorded"};
    expect_input_error(r, "no occlusion to replay");
  }
  // Marker names that do not match the model.
  {
    fingertrack::testing::TempDir d;
    io::Session s = testdata::make_session("S3_01", "S3", 50);
    s.marker_names[4] = "LBAF_renamed";
    const std::string m = testdata::write_dataset(d.path(), {s}, {"test"});
    EvaluateOptions r = options(out.path() + "/names");
    r.dataset = m;
    expect_input_error(r, "model expects markers the dataset lacks: LBAF");
    EXPECT_FALSE(fs::exists(out.path() + "/names"));
  }
  // No complete frame in the split.
  {
    fingertrack::testing::TempDir d;
    io::Session s = testdata::make_session("S3_01", "S3", 50, 60.0,
                                       [](int64_t t, int m) { return m == int(t % 9); });
    const std::string m = testdata::write_dataset(d.path(), {s}, {"test"});
    EvaluateOptions r = options(out.path() + "/empty");
    r.dataset = m;
    expect_input_error(r, "has no complete frames");
  }
  // Empty split, bad option values.
  {
    EvaluateOptions r = options(out.path() + "/val");
    r.split = "val";
    expect_input_error(r, "no session in split 'val'");
    r.split = "dev";
    expect_input_error(r, "split = 'dev'");
    r = options(out.path() + "/x");
    r.model = dir_.path() + "/missing.pt";
    expect_input_error(r, "no such model file");
  }
}

}  // namespace
}  // namespace fingertrack::eval
