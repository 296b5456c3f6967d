// `fingertrack dataset`: a recipe of takes the test writes itself (CSV, TSV, C3D cut from the
// real Qualisys recording), built, rebuilt (nothing to do), sharded + merged (equal to one
// build), verified, re-split, trained on, evaluated and exported; bad recipes are one-line
// errors that leave nothing behind.
#include <gmock/gmock.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fingertrack/core/files.h"
#include "fingertrack/io/bvh.h"
#include "fingertrack/io/c3d.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/marker_table.h"
#include "fingertrack/io/session.h"
#include "kinematic_session.h"
#include "test_support.h"

namespace fingertrack {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;
using testing::run_cli;
using testing::TempDir;

// Frames [a, b) of a recording, time kept.
io::MarkerRecording cut(const io::MarkerRecording& r, int64_t a, int64_t b) {
  io::MarkerRecording o = r;
  const size_t M = size_t(r.num_markers());
  o.time.assign(r.time.begin() + a, r.time.begin() + b);
  o.p.assign(r.p.begin() + long(size_t(a) * M * 3), r.p.begin() + long(size_t(b) * M * 3));
  o.visible.assign(r.visible.begin() + long(size_t(a) * M), r.visible.begin() + long(size_t(b) * M));
  return o;
}

// Three takes of two subjects from the real recording: a CSV (metres), a C3D and the TSV
// itself cut by a time range; a small calibration keeps it fast.
struct Lab {
  TempDir dir;
  std::string tsv = testing::shared_data("qualisys-glove/recording.tsv");
  Lab() {
    const io::MarkerRecording rec = io::read_marker_file(tsv);
    fs::create_directories(dir.file("raw"));
    io::write_marker_csv(dir.file("raw/a1.csv"), cut(rec, 0, 800));
    io::write_c3d(dir.file("raw/a2.c3d"), cut(rec, 800, 1400));
    write_recipe(recipe_text());
  }
  std::string recipe_text(const std::string& extra_take = "") const {
    std::ostringstream o;
    o << "name = \"lab\"\n"
      << "[defaults]\nhand = \"" << testing::config_path("hand/qualisys-glove13.toml") << "\"\n"
      << "[fusion]\ncalib_frames = 30\n"
      << "[[subjects]]\nname = \"A\"\n[[subjects]]\nname = \"B\"\n"
      << "[[takes]]\nname = \"a1\"\nmarkers = \"raw/a1.csv\"\nsubject = \"A\"\nsplit = \"train\"\n"
      << "map = \"" << testing::config_path("map/qualisys-glove13.toml") << "\"\n"
      << "[[takes]]\nname = \"a2\"\nmarkers = \"raw/a2.c3d\"\nsubject = \"A\"\nsplit = \"val\"\n"
      << "map = \"" << testing::config_path("map/qualisys-glove13.toml") << "\"\n"
      << "[[takes]]\nname = \"b1\"\nmarkers = \"" << tsv << "\"\nsubject = \"B\"\nsplit = \"test\"\n"
      << "start_s = 40.0\nend_s = 48.0\n"
      << "map = \"" << testing::config_path("map/qualisys-glove13.toml") << "\"\n"
      << extra_take;
    return o.str();
  }
  void write_recipe(const std::string& text) const { core::write_text_file_atomic(dir.file("dataset.toml"), text); }
  std::string recipe() const { return dir.file("dataset.toml"); }
};

std::string read_file(const std::string& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(DatasetCommand, BuildsRebuildsNothingVerifiesAndSplits) {
  Lab lab;
  const std::string out = lab.dir.file("D");
  testing::CommandResult r = run_cli("dataset build " + lab.recipe() + " --out " + out + " --jobs 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("3 takes built, 0 up to date, 2 calibrations"));
  const io::Manifest m = io::read_manifest(out);
  ASSERT_EQ(m.sessions.size(), 3u);
  EXPECT_EQ(m.sessions[0].file, "sessions/a1.h5");
  EXPECT_EQ(m.sessions[1].split, "val");
  EXPECT_EQ(m.sessions[2].subject, "B");
  for (const io::ManifestEntry& e : m.sessions) {
    const io::Session s = io::read_session(e.path);
    EXPECT_TRUE(s.has_fused()) << e.file;
    EXPECT_EQ(s.source, io::SessionSource::kRecorded);
  }
  // The TSV take holds 40 <= t < 48 s of the file: 800 frames at 100 Hz.
  EXPECT_EQ(io::read_session_info(m.sessions[2].path).num_frames, 800);
  EXPECT_TRUE(core::path_exists(lab.dir.file("D/card.md")));
  EXPECT_THAT(read_file(lab.dir.file("D/card.json")), HasSubstr("\"gap_p90_s\""));
  // The card links a page with a sample of each split (view/dataset_view.h).
  EXPECT_TRUE(core::path_exists(lab.dir.file("D/view.html")));
  EXPECT_THAT(read_file(lab.dir.file("D/card.md")), HasSubstr("[test](view.html#test)"));

  // Nothing changed: nothing is redone, the manifest stays.
  r = run_cli("dataset build " + lab.recipe() + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("0 takes built, 3 up to date, 0 calibrations"));

  r = run_cli("dataset verify " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("3 hashes checked: passed"));

  // Another recipe may not build into (and clean up) this one's folder.
  std::string other = lab.recipe_text();
  other.replace(other.find("name = \"lab\""), 12, "name = \"xyz\"");
  core::write_text_file_atomic(lab.dir.file("other.toml"), other);
  r = run_cli("-q dataset build " + lab.dir.file("other.toml") + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("holds dataset 'lab', built from another recipe than 'xyz'"));

  // A changed input of subject A redoes A's takes (one calibration over both), not B's.
  const io::MarkerRecording rec = io::read_marker_file(lab.dir.file("raw/a1.csv"));
  io::write_marker_csv(lab.dir.file("raw/a1.csv"), cut(rec, 0, 790));
  r = run_cli("dataset build " + lab.recipe() + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("2 takes built, 1 up to date, 1 calibrations"));

  // A session changed behind the build's back fails verify.
  {
    io::Session s = io::read_session(m.sessions[2].path);
    s.subject = "B";
    s.created_by = "someone else";
    io::write_session(m.sessions[2].path, s);
  }
  r = run_cli("dataset verify " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("content hash differs"));

  // Splits: by subject; by session with A in train and test leaks.
  r = run_cli("-q dataset split " + out + " --by subject --test A --out " + lab.dir.file("D/by_subject.toml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const io::Manifest bs = io::read_manifest(lab.dir.file("D/by_subject.toml"));
  EXPECT_EQ(bs.sessions[0].split, "test");
  EXPECT_EQ(bs.sessions[2].split, "train");
  r = run_cli("-q dataset split " + out + " --by session --test a2 --out " + lab.dir.file("D/leak.toml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("the split leaks: subject 'A' is in train and test"));
  EXPECT_FALSE(core::path_exists(lab.dir.file("D/leak.toml")));
  // ... unless the dataset's manifest allows it: then the re-split does too.
  {
    std::string text = read_file(lab.dir.file("D/manifest.toml"));
    const std::string no = "allow_subject_overlap = false";
    ASSERT_NE(text.find(no), std::string::npos) << text;
    text.replace(text.find(no), no.size(), "allow_subject_overlap = true");
    core::write_text_file_atomic(lab.dir.file("D/allows_overlap.toml"), text);
  }
  r = run_cli("-q dataset split " + lab.dir.file("D/allows_overlap.toml") + " --by session --test a2 --out " +
              lab.dir.file("D/overlap_split.toml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const io::Manifest ov = io::read_manifest(lab.dir.file("D/overlap_split.toml"));
  EXPECT_TRUE(ov.allow_subject_overlap);
  EXPECT_EQ(ov.sessions[1].split, "test");
  EXPECT_EQ(ov.sessions[0].split, "train");

  // By time within every take: train the first 60 %, val the next 10 %, test the rest; each
  // piece an entry with start_s / end_s that the readers honour.
  r = run_cli("-q dataset split " + out + " --by time --val-range 0.6:0.7 --test-range 0.7:1.0 --out " +
              lab.dir.file("D/by_time.toml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const io::Manifest bt = io::read_manifest(lab.dir.file("D/by_time.toml"));
  EXPECT_TRUE(bt.allow_subject_overlap);  // every subject is in every split by construction
  ASSERT_EQ(bt.sessions.size(), 9u);      // 3 takes x (train, val, test)
  for (size_t i = 0; i < 3; ++i) {
    const io::ManifestEntry &tr = bt.sessions[3 * i], &va = bt.sessions[3 * i + 1], &te = bt.sessions[3 * i + 2];
    SCOPED_TRACE(tr.file);
    EXPECT_EQ(tr.split + va.split + te.split, "trainvaltest");
    EXPECT_EQ(tr.path, te.path);
    EXPECT_TRUE(std::isnan(tr.start_s) && std::isnan(te.end_s));  // the ends stay open
    EXPECT_EQ(tr.end_s, va.start_s);
    EXPECT_EQ(va.end_s, te.start_s);
    const int64_t all = io::read_session_info(tr.path).num_frames;
    const int64_t a = io::read_entry_session(tr).num_frames, b = io::read_entry_session(va).num_frames,
                  c = io::read_entry_session(te).num_frames;
    EXPECT_EQ(a + b + c, all);  // every frame in exactly one piece
    EXPECT_NEAR(double(b), 0.1 * double(all), 1.0);
    EXPECT_NEAR(double(c), 0.3 * double(all), 1.0);
  }
  r = run_cli("inspect " + lab.dir.file("D/by_time.toml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("sessions/a1.h5 [start, "));
  // --gap-s: half a second at each boundary in no split, taken from train (before val) and
  // from val (before test).
  r = run_cli("-q dataset split " + out + " --by time --val-range 0.6:0.7 --test-range 0.7:1.0 --gap-s 0.5 --out " +
              lab.dir.file("D/by_time_gap.toml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const io::Manifest bg = io::read_manifest(lab.dir.file("D/by_time_gap.toml"));
  ASSERT_EQ(bg.sessions.size(), 9u);
  for (size_t i = 0; i < 3; ++i) {
    const io::ManifestEntry &tr = bg.sessions[3 * i], &va = bg.sessions[3 * i + 1], &te = bg.sessions[3 * i + 2];
    EXPECT_NEAR(tr.end_s, bt.sessions[3 * i].end_s - 0.5, 1e-9);
    EXPECT_EQ(va.start_s, bt.sessions[3 * i + 1].start_s);
    EXPECT_NEAR(va.end_s, te.start_s - 0.5, 1e-9);
    EXPECT_EQ(te.start_s, bt.sessions[3 * i + 2].start_s);  // test keeps its frames
    const io::Session info = io::read_session_info(tr.path);
    const int64_t kept = io::read_entry_session(tr).num_frames + io::read_entry_session(va).num_frames +
                         io::read_entry_session(te).num_frames;
    EXPECT_NEAR(double(info.num_frames - kept), 2 * 0.5 * info.fps, 2.0);
  }
  // A gap that swallows a piece: one line naming it.
  r = run_cli("dataset split " + out + " --by time --val-range 0.6:0.7 --test-range 0.7:1.0 --gap-s 1000 --out " +
              lab.dir.file("D/gap_too_long.toml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("holds no frame after the --gap-s"));
  EXPECT_FALSE(core::path_exists(lab.dir.file("D/gap_too_long.toml")));
  // Overlapping parts would put frames in two splits: one line, nothing written.
  r = run_cli("dataset split " + out + " --by time --val-range 0.6:0.8 --test-range 0.7:1.0 --out " +
              lab.dir.file("D/overlap.toml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--test-range: 0.7:1.0 overlaps --val-range 0.6:0.8"));
  EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << r.output;
  EXPECT_FALSE(core::path_exists(lab.dir.file("D/overlap.toml")));
}

// The new-user path end to end: takes -> dataset -> a marker-only model and a two-network
// model, each trained (small), evaluated and exported. The CSV take uses '-X' headers.
TEST(DatasetCommand, TakesToTrainedEvaluatedAndExportedModels) {
  Lab lab;
  {
    std::string text = read_file(lab.dir.file("raw/a1.csv"));
    const size_t eol = text.find('\n');
    std::string header = text.substr(0, eol);
    const char* const from[] = {".x", ".y", ".z"};
    const char* const to[] = {"-X", "-Y", "-Z"};
    for (int k = 0; k < 3; ++k)
      for (size_t at = header.find(from[k]); at != std::string::npos; at = header.find(from[k], at))
        header.replace(at, 2, to[k]);
    ASSERT_NE(header.find("-X"), std::string::npos) << header;
    core::write_text_file_atomic(lab.dir.file("raw/a1.csv"), header + text.substr(eol));
  }
  const std::string data = lab.dir.file("D");
  testing::CommandResult r = run_cli("dataset build " + lab.recipe() + " --out " + data + " --jobs 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string small = " --config " + testing::config_path("train/quick.toml") +
                            " --set trainer.max_epochs=2 --threads 1";
  struct Case {
    std::string name, train_args;
  };
  for (const Case& c : {Case{"markers_only", "--model marker --set data.targets=none"},
                        Case{"both", "--model both"}}) {
    SCOPED_TRACE(c.name);
    const std::string run = lab.dir.file("runs/" + c.name);
    r = run_cli("train --dataset " + data + " " + c.train_args + small + " --out " + run);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const std::string report = lab.dir.file("reports/" + c.name);
    r = run_cli("evaluate --model " + run + " --dataset " + data +
                " --scenario per-frame-k1 --no-reference --no-ik --no-figures --out " + report);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_TRUE(core::path_exists(report + "/report.json"));
    const std::string joints = read_file(report + "/joints.csv");
    // A marker-only model scores markers only; the two-network model has joint rows too.
    EXPECT_EQ(joints.find("model (tracker)") != std::string::npos, c.name == "both") << joints;
    r = run_cli("export --run " + run + " --out " + run + ".pt");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_TRUE(core::path_exists(run + ".pt"));
  }
}

// Takes with a BVH glove: markers (CSV) + the glove's orientations (BVH) of one simulated
// hand, built with the reference glove's hand model; the build fuses markers and glove.
TEST(DatasetCommand, GloveTakesAreFusedWithTheirBvh) {
  TempDir dir;
  fs::create_directories(dir.file("raw"));
  const hand::HandModel& hand = testing::reference_hand();
  std::vector<io::Session> truth;
  for (const char* take : {"g1", "g2"}) {
    testing::KinematicSessionOptions ko;
    ko.subject = "G";
    ko.name = take;
    ko.frames = 240;
    ko.glove = true;
    const double phase = take == std::string("g1") ? 0.0 : 0.7;
    truth.push_back(testing::make_kinematic_session(
        hand, ko,
        [&](double t, double* q) {
          for (int k = 0; k < hand.num_dofs(); ++k) q[k] = 0.25 + 0.2 * std::sin(2.0 * t + 0.5 * k + phase);
        },
        [](double t) {
          Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
          X.linear() = Eigen::AngleAxisd(0.4 * t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
          X.translation() = Eigen::Vector3d(0.05 * t, 1.0, 0.3);
          return X;
        },
        [](int64_t t, int m) { return m == 5 && t >= 100 && t < 120; }));  // the index tip hidden
    io::write_marker_csv(dir.file(std::string("raw/") + take + ".csv"), testing::marker_recording_of(truth.back()));
    io::write_bvh(dir.file(std::string("raw/") + take + ".bvh"), testing::glove_recording_of(truth.back()));
  }
  // The same takes with and without their glove files: the glove must come in and help.
  const auto recipe = [&](bool glove) {
    std::ostringstream o;
    o << "name = \"glove\"\n[defaults]\nhand = \"" << testing::config_path("hand/pavllo2018.toml") << "\"\n"
      << "[fusion]\ncalib_frames = 30\n[[subjects]]\nname = \"G\"\n";
    for (const char* take : {"g1", "g2"}) {
      o << "[[takes]]\nname = \"" << take << "\"\nmarkers = \"raw/" << take << ".csv\"\n";
      if (glove) o << "glove = \"raw/" << take << ".bvh\"\noffset_ms = 0.0\n";
      o << "subject = \"G\"\nsplit = \"" << (take == std::string("g1") ? "train" : "val") << "\"\n";
    }
    return o.str();
  };
  // Mean |fused - true angle| over valid frames and DoFs, degrees; worst glove residual.
  struct Score {
    double mean_err_deg = 0.0, worst_glove_deg = 0.0;
  };
  const auto score = [&](const io::Session& s, const io::Session& truth_s) {
    Score sc;
    const int J = s.num_joints();
    int64_t valid = 0;
    for (int64_t t = 0; t < s.num_frames; ++t) {
      if (!s.fused_valid[size_t(t)]) continue;
      ++valid;
      sc.worst_glove_deg = std::max(sc.worst_glove_deg, double(s.fused_residual[size_t(t) * 2 + 1]) * 180.0 / M_PI);
      for (int j = 0; j < J; ++j)
        sc.mean_err_deg += std::abs(double(s.fused_angles[size_t(t) * J + j]) - double(truth_s.truth_angles[size_t(t) * J + j]));
    }
    EXPECT_GT(valid, s.num_frames * 9 / 10);
    sc.mean_err_deg *= 180.0 / M_PI / double(std::max<int64_t>(valid, 1) * J);
    return sc;
  };
  core::write_text_file_atomic(dir.file("glove.toml"), recipe(true));
  core::write_text_file_atomic(dir.file("markers.toml"), recipe(false));
  testing::CommandResult r = run_cli("dataset build " + dir.file("glove.toml") + " --out " + dir.file("G") + " --no-card");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("2 takes built, 0 up to date, 1 calibrations"));
  // offset_ms is declared: no search for an offset inside the session (nor a warning of it).
  EXPECT_THAT(r.output, Not(HasSubstr("time offset")));
  r = run_cli("-q dataset build " + dir.file("markers.toml") + " --out " + dir.file("M") + " --no-card");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (int i = 0; i < 2; ++i) {
    const std::string take = i == 0 ? "g1" : "g2";
    SCOPED_TRACE(take);
    const io::Session s = io::read_session(dir.file("G/sessions/" + take + ".h5"));
    const io::Session m = io::read_session(dir.file("M/sessions/" + take + ".h5"));
    EXPECT_EQ(s.sensor_names, hand.sensor_names());  // the glove came in
    EXPECT_EQ(m.num_sensors(), 0);
    ASSERT_TRUE(s.has_fused() && m.has_fused());
    ASSERT_EQ(s.num_frames, truth[size_t(i)].num_frames);
    ASSERT_EQ(m.num_frames, truth[size_t(i)].num_frames);
    EXPECT_THAT(read_file(dir.file("G/sessions/" + take + ".fusion.json")), HasSubstr("\"glove\": true"));
    const Score with = score(s, truth[size_t(i)]), without = score(m, truth[size_t(i)]);
    std::printf("[ measured ] %s: mean |angle error| %.2f deg with the glove, %.2f deg markers only; worst glove residual %.2f deg\n",
                take.c_str(), with.mean_err_deg, without.mean_err_deg, with.worst_glove_deg);
    EXPECT_LT(with.worst_glove_deg, 3.0);
    EXPECT_LT(with.mean_err_deg, without.mean_err_deg);
  }
}

TEST(DatasetCommand, ShardedBuildMergedEqualsSingleBuild) {
  Lab lab;
  // --out folders whose parents do not exist yet: created with them.
  const std::string single = lab.dir.file("new/data/S"), a = lab.dir.file("A"), b = lab.dir.file("B"),
                    merged = lab.dir.file("merged/M");
  ASSERT_EQ(run_cli("-q dataset build " + lab.recipe() + " --out " + single).exit_code, 0);
  testing::CommandResult r = run_cli("dataset build " + lab.recipe() + " --out " + a + " --shard 1/2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("dataset merge"));
  EXPECT_FALSE(core::path_exists(a + "/manifest.toml"));
  // Merging before every shard ran names the missing take and writes nothing.
  r = run_cli("-q dataset merge " + lab.recipe() + " " + a + " --out " + merged);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("take 'a2' is not built"));
  EXPECT_FALSE(core::path_exists(lab.dir.file("merged")));
  ASSERT_EQ(run_cli("-q dataset build " + lab.recipe() + " --out " + b + " --shard 2/2").exit_code, 0);
  r = run_cli("-q dataset merge " + lab.recipe() + " " + a + " " + b + " --out " + merged);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(read_file(merged + "/manifest.toml"), read_file(single + "/manifest.toml"));
  EXPECT_EQ(read_file(merged + "/card.json"), read_file(single + "/card.json"));
  for (const char* take : {"a1", "a2", "b1"}) {
    const io::Session x = io::read_session(single + "/sessions/" + take + ".h5");
    const io::Session y = io::read_session(merged + "/sessions/" + take + ".h5");
    EXPECT_EQ(x.fused_angles, y.fused_angles) << take;
    EXPECT_EQ(x.fused_valid, y.fused_valid) << take;
    EXPECT_EQ(x.markers_visible, y.markers_visible) << take;  // (p_W holds NaN: compare bytes)
    ASSERT_EQ(x.markers_p_W.size(), y.markers_p_W.size());
    EXPECT_EQ(std::memcmp(x.markers_p_W.data(), y.markers_p_W.data(), x.markers_p_W.size() * sizeof(float)), 0) << take;
  }
  EXPECT_EQ(run_cli("-q dataset verify " + merged).exit_code, 0);
}

// calibration = "subject" pools a subject's held-out takes into its calibration and says so;
// "subject-train" calibrates on its train takes only and applies that to the others; a
// subject without a train take (B) is calibrated on its own takes.
TEST(DatasetCommand, SubjectTrainCalibratesOnTheTrainTakesOnly) {
  Lab lab;
  const auto scales = [&](const std::string& dir, const std::string& take) {
    const std::string j = read_file(lab.dir.file(dir + "/sessions/" + take + ".fusion.json"));
    const size_t at = j.find("\"scales\"");
    return j.substr(at, j.find('}', at) - at);
  };
  testing::CommandResult r = run_cli("dataset build " + lab.recipe() + " --out " + lab.dir.file("P") + " --no-card");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("subject 'A' is calibrated over its train take(s) a1 and held-out take(s) a2 (val)"));
  EXPECT_THAT(r.output, HasSubstr("calibration = \"subject-train\" calibrates on the train takes only"));
  EXPECT_THAT(r.output, Not(HasSubstr("subject 'B' is calibrated over")));  // test takes only: nothing pooled
  // The real take's hand is far from the unfitted template (palm 1.29 x as long): said, with the remedy.
  EXPECT_THAT(r.output, HasSubstr("the hand model does not fit subject 'A': palm length x1."));
  EXPECT_THAT(r.output, HasSubstr("fingertrack model fit --template " + testing::config_path("hand/qualisys-glove13.toml")));

  std::string text = lab.recipe_text();
  text.replace(text.find("name = \"lab\"\n"), 13, "name = \"lab\"\ncalibration = \"subject-train\"\n");
  lab.write_recipe(text);
  r = run_cli("dataset build " + lab.recipe() + " --out " + lab.dir.file("T") + " --no-card");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, Not(HasSubstr("is calibrated over its train take(s)")));
  EXPECT_THAT(r.output, HasSubstr("calibrated subject 'A' over 1 take(s), applied to a2 (val)"));
  EXPECT_THAT(r.output, HasSubstr("2 calibrations"));
  EXPECT_THAT(read_file(lab.dir.file("T/sessions/a2.fusion.json")), HasSubstr("from the subject's train takes a1"));
  EXPECT_EQ(scales("T", "a2"), scales("T", "a1"));  // a1's calibration, applied
  EXPECT_NE(scales("T", "a1"), scales("P", "a1"));  // not pooled with a2's frames
  // Nothing changed: nothing redone.
  r = run_cli("dataset build " + lab.recipe() + " --out " + lab.dir.file("T") + " --no-card");
  EXPECT_THAT(r.output, HasSubstr("0 takes built, 3 up to date, 0 calibrations"));
  text.replace(text.find("subject-train"), 13, "subject-tran");
  lab.write_recipe(text);
  r = run_cli("dataset build " + lab.recipe() + " --out " + lab.dir.file("X"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("must be \"subject\", \"subject-train\" or \"take\", not 'subject-tran'"));
}

TEST(DatasetCommand, BadRecipesAreOneLineErrorsThatWriteNothing) {
  Lab lab;
  const std::string out = lab.dir.file("D");
  const std::string good = lab.recipe_text();
  struct Case {
    std::string text, message;
  };
  const std::vector<Case> cases = {
      {good + "[[takes]]\nname = \"x\"\nmarkers = \"raw/none.csv\"\nsubject = \"A\"\nsplit = \"train\"\n",
       "'takes[3].markers' names 'raw/none.csv', which is not a file"},
      {good + "[[takes]]\nname = \"x\"\nmarkers = \"raw/a1.csv\"\nsubject = \"C\"\nsplit = \"train\"\n",
       "'takes[3].subject' 'C' is not declared in [[subjects]]"},
      {good + "[[takes]]\nname = \"x\"\nmarkers = \"" + lab.tsv + "\"\nsubject = \"B\"\nsplit = \"test\"\nstart_s = 45.0\n",
       "'takes[3].start_s' / end_s: take 'x' overlaps take 'b1'"},
      {good + "[[takes]]\nname = \"x\"\nmarkers = \"" + lab.tsv + "\"\nsubject = \"A\"\nsplit = \"test\"\nstart_s = 50.0\n",
       "'takes[3].split' = test leaks: subject 'A' is also in train"},
      {good + "[[takes]]\nname = \"x\"\nmarkers = \"raw/a1.csv\"\nsubject = \"A\"\nsplit = \"train\"\ncolour = 1\n",
       "takes[3].colour"},
  };
  for (const Case& c : cases) {
    lab.write_recipe(c.text);
    const testing::CommandResult r = run_cli("dataset build " + lab.recipe() + " --out " + out);
    EXPECT_EQ(r.exit_code, 1) << c.message;
    EXPECT_THAT(r.output, StartsWith("fingertrack: error: " + lab.recipe() + ":")) << r.output;
    EXPECT_THAT(r.output, HasSubstr(c.message));
    EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << r.output;
    EXPECT_FALSE(core::path_exists(out)) << c.message;
  }
  // A take whose markers do not fit the model fails at import: the recipe line is named and
  // no folder is left.
  core::write_text_file_atomic(lab.dir.file("raw/bad.csv"), "time,foo X,foo Y,foo Z\n0,1,2,3\n0.01,1,2,3\n0.02,1,2,3\n");
  lab.write_recipe(good + "[[takes]]\nname = \"x\"\nmarkers = \"raw/bad.csv\"\nsubject = \"A\"\nsplit = \"train\"\n");
  const testing::CommandResult r = run_cli("-q dataset build " + lab.recipe() + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, StartsWith("fingertrack: error: " + lab.recipe() + ":"));
  EXPECT_THAT(r.output, HasSubstr("take 'x': "));
  EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << r.output;
  EXPECT_FALSE(core::path_exists(out));
}

TEST(DatasetCommand, ShippedRecipesParse) {
  // The template's raw files do not exist: the error names its first take's marker file.
  const testing::CommandResult r =
      run_cli("dataset build " + testing::source_dir() + "/datasets/TEMPLATE --out /nonexistent-dir/x");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("'takes[0].markers' names 'raw/P01_t1.csv', which is not a file"));
}

TEST(DatasetCommand, ATestOnlySimulatedRecipeRebuildsWhenABaseChanges) {
  // child.toml -> mid.toml -> configs/sim/shift/fast.toml -> default-2026-12.toml: a short
  // test-only scenario; fusion without calibration keeps it quick.
  TempDir dir;
  auto write_mid = [&](double tremor) {
    core::write_text_file_atomic(dir.file("mid.toml"), "base = \"" + testing::config_path("sim/shift/fast.toml") +
                                                     "\"\n[motion]\ntremor_deg = " + std::to_string(tremor) + "\n");
  };
  write_mid(0.5);
  core::write_text_file_atomic(dir.file("child.toml"),
                         "base = \"mid.toml\"\n[dataset]\ntest_minutes = 0.2\nsession_minutes = 0.1\n");
  core::write_text_file_atomic(dir.file("dataset.toml"),
                         "name = \"tiny-shift\"\n[simulate]\nscenario = \"child.toml\"\n"
                         "[fusion]\ncalibrate = false\ncompare = false\nestimate_offset = false\n");
  const std::string out = dir.file("D");
  testing::CommandResult r = run_cli("dataset build " + dir.file("dataset.toml") + " --out " + out + " --jobs 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("2 takes built, 0 up to date"));
  const io::Manifest m = io::read_manifest(out);
  ASSERT_EQ(m.sessions.size(), 2u);
  for (const io::ManifestEntry& e : m.sessions) {
    EXPECT_EQ(e.split, "test") << e.file;
    EXPECT_EQ(e.subject, "S4") << e.file;
  }
  r = run_cli("dataset build " + dir.file("dataset.toml") + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("0 takes built, 2 up to date"));
  // A base two files up changes: the sessions are simulated and fused again.
  write_mid(0.6);
  r = run_cli("dataset build " + dir.file("dataset.toml") + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("2 takes built, 0 up to date"));
}

}  // namespace
}  // namespace fingertrack
