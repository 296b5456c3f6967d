// The incremental plan: every take's key (its inputs' content, its recipe fields, its
// calibration's takes) and whether its outputs are up to date.
#include "build_steps.h"

#include <filesystem>
#include <map>
#include <sstream>

#include "fingertrack/core/files.h"
#include "fingertrack/fusion/fuse.h"

namespace fingertrack::dataset::detail {

namespace fs = std::filesystem;

namespace {

std::string hand_text(const TakeSpec& k) {
  if (!k.hand.empty()) return core::read_text_file(k.hand);
  return io::read_session_info(k.session).hand_model;
}

std::string input_key(const Recipe& r, const TakeSpec& k) {
  std::ostringstream o;
  o.precision(17);
  o << kKeyVersion << "|fusion:" << r.fusion_key << "|scope:" << int(r.calibration) << "|name:" << k.name
    << "|subject:" << k.subject << "|split:" << k.split << "|units:" << k.units << "|rate:" << k.marker_rate
    << "|fps:" << k.fps << "|offset:" << k.offset_ms << "|range:" << k.start_s << "," << k.end_s << "|pose:"
    << k.pose_begin_s << "," << k.pose_end_s;
  o << "|markers:" << (k.markers.empty() ? "" : file_hash(k.markers));
  o << "|session:" << (k.session.empty() ? "" : file_hash(k.session));
  o << "|glove:" << (k.glove.empty() ? "" : file_hash(k.glove));
  o << "|hand:" << text_hash(hand_text(k));
  o << "|map:" << (k.map.empty() ? "" : file_hash(k.map));
  return text_hash(o.str());
}

}  // namespace

// Keys of every take (input key, then the subject's calibration folded in: the keys of the
// takes whose frames calibrate it).
std::vector<std::unique_ptr<Work>> plan(const Recipe& recipe, const std::vector<TakeSpec>& takes, const BuildOptions& bo) {
  std::vector<std::unique_ptr<Work>> work;
  std::set<std::string> with_train;
  for (const TakeSpec& t : takes) {
    auto w = std::make_unique<Work>();
    w->spec = t;
    work.push_back(std::move(w));
    if (t.split == "train") with_train.insert(t.subject);
  }
  detail::parallel_for(int(work.size()), bo.jobs, [&](int i) { work[size_t(i)]->input_key = input_key(recipe, work[size_t(i)]->spec); });
  std::map<std::string, std::string> subject_keys;
  for (const auto& w : work) {
    w->source = recipe.calibration != CalibrationScope::kSubjectTrain || w->spec.split == "train" ||
                !with_train.count(w->spec.subject);
    if (w->source) subject_keys[w->spec.subject] += w->input_key + ",";
  }
  for (size_t i = 0; i < work.size(); ++i) {
    Work& w = *work[i];
    w.key = recipe.calibration != CalibrationScope::kTake ? text_hash(w.input_key + "|" + subject_keys[w.spec.subject])
                                                          : w.input_key;
    w.mine = int(i % size_t(bo.shard_count)) == bo.shard_index - 1;
  }
  return work;
}

bool up_to_date(const std::string& out_dir, const std::string& take, const std::string& key, TakeState* st) {
  if (!detail::read_state(detail::state_path(out_dir, take), st) || st->key != key) return false;
  const fs::path session = fs::path(out_dir) / st->session;
  return core::path_exists(session.string()) && core::path_exists(fusion::summary_path(session.string()));
}

}  // namespace fingertrack::dataset::detail
