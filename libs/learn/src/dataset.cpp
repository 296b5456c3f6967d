#include "fingertrack/learn/dataset.h"

#include <cmath>
#include <map>
#include <memory>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/strings.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/session.h"
#include "fingertrack/runtime/object_space.h"

namespace fingertrack::learn {

namespace {

// Accumulates sessions one at a time, so only one session's raw arrays live in memory.
class DatasetBuilder {
 public:
  DatasetBuilder(const DataOptions& options, std::string where)
      : options_(options), where_(std::move(where)) {
    ds_.targets = options.targets;
    ds_.train.name = "train";
    ds_.val.name = "val";
  }

  TrainingSet& dataset() { return ds_; }

  // The first session sets the layout from its hand model; the callers check that later ones
  // share it (for_each_session, check_same_layout).
  void set_layout(const io::Session& s, const std::string& path) {
    FT_CHECK_INPUT(!s.hand_model.empty() || !options_.hand_model.empty(), path,
                   "the session has no hand_model attribute: cannot build the template (set "
                   "data.hand_model to the hand model config it was recorded with)");
    const hand::HandModel model = options_.hand_model.empty()
                                ? hand::HandModel::parse(s.hand_model, path + " attribute hand_model")
                                : hand::HandModel::load(options_.hand_model);
    FT_CHECK_INPUT(model.marker_names() == s.marker_names, path,
                   "the session's marker_names do not match its hand model (",
                   io::first_name_difference(model.marker_names(), s.marker_names), ")");
    FT_CHECK_INPUT(model.joint_names() == s.joint_names, path,
                   "the session's joint_names do not match its hand model (",
                   io::first_name_difference(model.joint_names(), s.joint_names), ")");
    ds_.marker_names = s.marker_names;
    ds_.joint_names = s.joint_names;
    ds_.alignment_markers = model.alignment_markers();
    FT_CHECK_INPUT(ds_.alignment_markers.size() >= 3, path, "the hand model has ",
                   ds_.alignment_markers.size(), " alignment markers, need at least 3");
    ds_.template_H = model.rest_markers_H().cast<float>();
    ds_.hand = model.hand_side();
    ds_.hand_model_text = model.config_text();
    have_layout_ = true;
  }

  void add(const io::Session& s, const std::string& path, const std::string& subject,
           const std::string& split) {
    if (!have_layout_) set_layout(s, path);
    SessionUsage u;
    u.name = s.session;
    u.path = path;
    u.subject = subject;
    u.split = split;
    u.frames = s.num_frames;
    if (split == "train" || split == "val") {
      const bool none = options_.targets == TargetSource::kNone;
      const bool fused = options_.targets == TargetSource::kFused;
      const std::vector<float>& targets = fused ? s.fused_angles : s.truth_angles;
      FT_CHECK_INPUT(none || !targets.empty(), path, "session '", s.session, "' has no ",
                     fused ? "/fused group (run `fingertrack fuse` on it first, set "
                             "data.targets = \"truth\" for simulated sessions, or "
                             "data.targets = \"none\" to train the marker predictor on markers only)"
                           : "/truth group (data.targets = \"truth\" needs simulated sessions)");
      SplitData& d = split == "train" ? ds_.train : ds_.val;
      extract(s, none ? nullptr : &targets, fused, int32_t(ds_.sessions.size()), &d, &u);
      if (split == "train") count_patterns(s);
    }
    ds_.sessions.push_back(u);
  }

  void finish() {
    for (const auto& [pattern, n] : patterns_) ds_.train_visibility.push_back({pattern, n});
    for (SplitData* d : {&ds_.train, &ds_.val}) {
      bool any_session = false;
      for (const SessionUsage& u : ds_.sessions) any_session |= u.split == d->name;
      FT_CHECK_INPUT(any_session, where_, "the ", d->name, " split is empty: the manifest lists no ",
                     d->name, " session");
      if (d->frames > 0) continue;
      std::ostringstream os;
      os << "no usable frames in the " << d->name << " split (a usable frame has every marker "
         << "visible" << (options_.targets == TargetSource::kNone ? "" : ", finite targets")
         << (options_.targets == TargetSource::kFused ? ", /fused/valid = 1" : "")
         << " and a non-degenerate alignment):";
      for (const SessionUsage& u : ds_.sessions)
        if (u.split == d->name)
          os << " " << u.name << ": " << u.frames << " frames, " << u.occluded << " with missing markers, "
             << u.invalid << " not valid, " << u.bad_target << " with bad targets, "
             << u.bad_alignment << " with a degenerate alignment;";
      throw core::InputError(where_, os.str());
    }
  }

 private:
  // targets == nullptr (data.targets = "none"): markers only, no angles kept or required.
  void extract(const io::Session& s, const std::vector<float>* targets, bool fused, int32_t index,
               SplitData* d, SessionUsage* u) {
    const int M = s.num_markers(), J = s.num_joints();
    FT_CHECK_INPUT(!fused || int64_t(s.fused_valid.size()) == s.num_frames, u->path,
                   "/fused/valid has ", s.fused_valid.size(), " entries for ", s.num_frames,
                   " frames");
    std::vector<uint8_t> all_visible(M, 1);
    std::vector<float> p_O(3 * M);
    int64_t usable = 0;
    for (int64_t t = 0; t < s.num_frames; ++t) {
      const float* p = &s.markers_p_W[size_t(t) * M * 3];
      const uint8_t* vis = &s.markers_visible[size_t(t) * M];
      bool complete = true;
      for (int m = 0; m < M && complete; ++m)
        complete = vis[m] != 0 && std::isfinite(p[3 * m]) && std::isfinite(p[3 * m + 1]) &&
                   std::isfinite(p[3 * m + 2]);
      if (!complete) { ++u->occluded; continue; }
      if (fused && s.fused_valid[size_t(t)] == 0) { ++u->invalid; continue; }
      const float* y = targets ? &(*targets)[size_t(t) * J] : nullptr;
      bool finite = true;
      for (int j = 0; y && j < J; ++j) finite = finite && std::isfinite(y[j]);
      if (!finite) { ++u->bad_target; continue; }
      if (runtime::to_object_space(ds_.template_H, p, all_visible.data(), true, ds_.alignment_markers,
                          p_O.data(), nullptr) != core::AlignStatus::kOk) {
        ++u->bad_alignment;
        continue;
      }
      if (usable++ % options_.stride != 0) continue;
      d->markers_O.insert(d->markers_O.end(), p_O.begin(), p_O.end());
      if (y) d->angles.insert(d->angles.end(), y, y + J);
      d->session.push_back(index);
      ++d->frames;
      ++u->used;
    }
  }

  void count_patterns(const io::Session& s) {
    const int M = s.num_markers();
    std::vector<uint8_t> pattern(M);
    for (int64_t t = 0; t < s.num_frames; ++t) {
      for (int m = 0; m < M; ++m) {
        const float* p = &s.markers_p_W[(size_t(t) * M + m) * 3];
        pattern[m] = s.markers_visible[size_t(t) * M + m] != 0 && std::isfinite(p[0]) &&
                     std::isfinite(p[1]) && std::isfinite(p[2]);
      }
      ++patterns_[pattern];
    }
  }

  DataOptions options_;
  std::string where_;
  TrainingSet ds_;
  bool have_layout_ = false;
  std::map<std::vector<uint8_t>, int64_t> patterns_;
};

}  // namespace

std::string TrainingSet::fingerprint() const {
  std::ostringstream os;
  os << "targets=" << to_string(targets) << ";markers=" << core::join(marker_names) << ";joints="
     << core::join(joint_names) << ";";
  for (const SessionUsage& u : sessions)
    os << u.name << ":" << u.split << ":" << u.frames << ":" << u.used << ";";
  return os.str();
}

std::string TrainingSet::describe() const {
  std::ostringstream os;
  os << "dataset '" << name << "' (" << manifest_path << "): " << num_markers() << " markers, "
     << num_joints() << " joint angles, targets " << to_string(targets) << "\n";
  os << "  train " << train.frames << " frames, val " << val.frames << " frames\n";
  for (const SessionUsage& u : sessions) {
    os << "  " << u.split << " " << u.name << " (" << u.subject << "): " << u.frames << " frames";
    if (u.split != "test")
      os << ", " << u.used << " used; left out " << u.occluded << " with missing markers, "
         << u.invalid << " not valid, " << u.bad_target << " bad targets, " << u.bad_alignment
         << " degenerate";
    os << "\n";
  }
  return os.str();
}

TrainingSet load_training_set(const std::string& path, const DataOptions& options) {
  const io::Manifest manifest = io::read_manifest(path);
  DatasetBuilder builder(options, manifest.path);
  for (const std::string split : {"train", "val", "test"}) {
    io::SessionVisitOptions vo;
    vo.read.imu = false;
    vo.read.pred = false;
    // Test sessions only take part in the layout check.
    const bool keep = split != "test";
    vo.attributes_only = !keep;
    vo.read.truth = options.targets == TargetSource::kTruth;
    vo.read.fused = options.targets == TargetSource::kFused;
    io::for_each_session(manifest, split, [&](const io::ManifestEntry& e, const io::Session& s) {
      builder.add(s, e.path, e.subject, split);
      builder.dataset().sessions.back().start_s = e.start_s;
      builder.dataset().sessions.back().end_s = e.end_s;
    }, vo);
  }
  builder.finish();
  TrainingSet ds = std::move(builder.dataset());
  ds.name = manifest.name;
  ds.manifest_path = manifest.path;
  ds.manifest_text = core::read_text_file(manifest.path);
  return ds;
}

TrainingSet make_training_set(const std::vector<const io::Session*>& sessions,
                     const std::vector<std::string>& splits, const DataOptions& options,
                     const std::string& where) {
  FT_ASSERT(sessions.size() == splits.size(), "make_training_set: ", sessions.size(), " sessions, ",
            splits.size(), " splits");
  DatasetBuilder builder(options, where);
  for (size_t i = 0; i < sessions.size(); ++i) {
    FT_CHECK_INPUT(splits[i] == "train" || splits[i] == "val" || splits[i] == "test", where,
                   "split '", splits[i], "' of session ", i, ": expected train, val or test");
    const std::string label = where + "[" + std::to_string(i) + "]";
    if (i > 0) io::check_same_layout(*sessions[0], where + "[0]", *sessions[i], label, where);
    builder.add(*sessions[i], label, sessions[i]->subject, splits[i]);
  }
  builder.finish();
  TrainingSet ds = std::move(builder.dataset());
  ds.name = where;
  ds.manifest_path = where;
  return ds;
}

}  // namespace fingertrack::learn
