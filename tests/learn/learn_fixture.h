#pragma once
// Synthetic training data for the learn tests: the shared kinematic generator
// (tests/support/kinematic_session.h) on smooth random angles and wrist poses, written as
// session files with a manifest.
#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/session.h"
#include "fingertrack/learn/train_options.h"
#include "kinematic_session.h"
#include "test_support.h"

namespace fingertrack::testing {

struct SynthOptions {
  int64_t frames = 300;
  uint64_t seed = 1;
  double occlusion_rate = 0.1;   // per frame: one random marker hidden with this probability
  bool fused = true;             // write a /fused group (= truth, a few invalid frames)
  bool truth = true;
  int invalid_every = 25;        // every n-th frame has /fused/valid = 0 (0 = none)
};

inline io::Session make_synth_session(const std::string& subject, const std::string& name,
                                  const SynthOptions& o = {}) {
  const hand::HandModel& model = reference_hand();
  const int M = model.num_markers(), J = model.num_dofs();
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits();
  std::vector<double> phase(static_cast<size_t>(J)), freq(static_cast<size_t>(J));
  for (int j = 0; j < J; ++j) {
    phase[size_t(j)] = 6.283 * u(rng);
    freq[size_t(j)] = 0.2 + 0.8 * u(rng);
  }
  const Eigen::Vector3d axis = Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5).normalized();
  KinematicSessionOptions ko;
  ko.subject = subject;
  ko.name = name;
  ko.frames = o.frames;
  ko.truth = o.truth;
  int hidden = -1;  // per frame: drawn when the generator asks about its first marker
  io::Session s = make_kinematic_session(
      model, ko,
      [&](double time, double* q) {
        for (int j = 0; j < J; ++j) {
          const double mid = 0.5 * (lo[j] + hi[j]), amp = 0.4 * (hi[j] - lo[j]);
          q[j] = mid + amp * std::sin(6.283 * freq[size_t(j)] * time + phase[size_t(j)]);
        }
      },
      [&](double time) {
        Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();
        X_WH.linear() =
            Eigen::AngleAxisd(0.8 * std::sin(0.3 * time) + double(o.seed % 7), axis).toRotationMatrix();
        X_WH.translation() = Eigen::Vector3d(0.2 * std::sin(0.5 * time), 0.1 * std::cos(0.4 * time), 1.0);
        return X_WH;
      },
      [&](int64_t, int m) {
        if (m == 0) hidden = u(rng) < o.occlusion_rate ? int(u(rng) * M) % M : -1;
        return m == hidden;
      });
  if (o.fused) {
    s.fused_angles = s.truth_angles;
    s.fused_X_WH = s.truth_X_WH;
    s.fused_valid.assign(size_t(o.frames), 1);
    s.fused_residual.assign(size_t(o.frames * 2), 0.001f);
    if (o.invalid_every > 0)
      for (int64_t t = 0; t < o.frames; t += o.invalid_every) s.fused_valid[size_t(t)] = 0;
  }
  return s;
}

struct SynthEntry {
  std::string subject, split;
  SynthOptions options;
};

// Writes one session file per entry and DIR/manifest.toml; returns the manifest path. The
// manifest is written as text, so the tests can also make ones the manifest writer refuses.
inline std::string write_synth_dataset(const std::string& dir, const std::vector<SynthEntry>& entries,
                                       bool allow_subject_overlap = false) {
  std::string text = "name = \"synthetic\"\nallow_subject_overlap = ";
  text += allow_subject_overlap ? "true\n" : "false\n";
  for (size_t i = 0; i < entries.size(); ++i) {
    const std::string name = entries[i].subject + "_" + std::to_string(i + 1);
    SynthOptions o = entries[i].options;
    if (o.seed == 1) o.seed = 100 + i;
    io::write_session(dir + "/" + name + ".h5", make_synth_session(entries[i].subject, name, o));
    text += "\n[[sessions]]\nfile = \"" + name + ".h5\"\nsubject = \"" + entries[i].subject +
            "\"\nsplit = \"" + entries[i].split + "\"\n";
  }
  const std::string path = dir + "/manifest.toml";
  core::write_text_file_atomic(path, text);
  return path;
}

// The standard small dataset: two train sessions, one val, one test.
inline std::string write_small_dataset(const std::string& dir, int64_t frames = 300) {
  SynthOptions o;
  o.frames = frames;
  return write_synth_dataset(dir, {{"S1", "train", o}, {"S2", "train", o}, {"S3", "val", o},
                                   {"S4", "test", o}});
}

// Tiny, fast training options for tests.
inline learn::TrainOptions tiny_options() {
  learn::TrainOptions o;
  o.threads = 1;
  o.data.targets = learn::TargetSource::kTruth;
  o.marker.hidden = {16};
  o.marker.dropout = {0.0};
  o.joint.hidden = {16, 16};
  o.joint.dropout = {0.1, 0.0};
  o.trainer.batch_size = 32;
  o.trainer.max_epochs = 4;
  o.output.plot = false;
  o.output.progress = false;
  return o;
}

}  // namespace fingertrack::testing
