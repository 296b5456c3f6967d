#include "fingertrack/eval/runner.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include "fingertrack/core/error.h"

namespace fingertrack::eval {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

FillerMethod::FillerMethod(std::unique_ptr<MarkerFiller> filler, std::string label)
    : filler_(std::move(filler)), label_(std::move(label)) {
  FT_ASSERT(filler_ != nullptr, "FillerMethod needs a filler");
  if (label_.empty()) label_ = filler_->name();
}

void FillerMethod::reset(const EvalSequence& sequence) {
  FT_CHECK_INPUT(sequence.num_markers() == filler_->num_markers(), sequence.name,
                 label_, " was built for ", filler_->num_markers(), " markers, the session has ",
                 sequence.num_markers());
  filler_->reset();
}

void FillerMethod::step(double t, const double* p_W, const uint8_t* visible, double* out_p_W,
                        double*) {
  filler_->step(t, p_W, visible, out_p_W);
}

void RunOptions::validate() const {
  FT_CHECK_INPUT(tso_bin_s > 0 && std::isfinite(tso_bin_s), "run options", "tso_bin_s = ",
                 tso_bin_s, ": must be > 0");
  FT_CHECK_INPUT(tso_max_s >= tso_bin_s, "run options", "tso_max_s = ", tso_max_s,
                 ": must be >= tso_bin_s (", tso_bin_s, ")");
}

MethodResult run_method(StreamMethod& method, const std::vector<EvalSequence>& sequences,
                        const std::vector<occlusion::OcclusionMask>& masks,
                        const std::string& scenario, const RunOptions& options) {
  options.validate();
  FT_ASSERT(sequences.empty() ? masks.empty() : masks.size() % sequences.size() == 0 && !masks.empty(),
            sequences.size(), " sequences but ", masks.size(), " masks");
  const auto start = std::chrono::steady_clock::now();
  MethodResult r;
  r.method = method.name();
  r.scenario = scenario;
  r.has_markers = method.outputs_markers();
  r.has_joints = method.outputs_joints();
  r.tso_bin_s = options.tso_bin_s;
  r.occluded = MarkerErrorAccumulator(options.keep_samples);
  const int bins = int(std::ceil(options.tso_max_s / options.tso_bin_s - 1e-9)) + 1;
  r.by_time_since_occlusion.assign(bins, MarkerErrorAccumulator(false));
  if (sequences.empty()) return r;

  const EvalSequence& first = sequences.front();
  const int M = first.num_markers();
  r.marker_names = first.marker_names;
  r.per_marker.assign(M, MarkerErrorAccumulator(false));
  const bool score_joints = r.has_joints && first.has_angles();
  if (score_joints) {
    r.joints.emplace(first.joint_names, first.joint_fingers, options.keep_samples);
    r.joints_occluded_frames.emplace(first.joint_names, first.joint_fingers, false);
  }
  std::vector<double> in(3 * M), out(3 * M), angles;
  std::vector<uint8_t> vis(M);
  for (size_t s = 0; s < masks.size(); ++s) {
    const EvalSequence& q = sequences[s % sequences.size()];
    const occlusion::OcclusionMask& mask = masks[s];
    FT_CHECK_INPUT(q.marker_names == first.marker_names, q.name,
                   "marker layout differs from ", first.name, " (sessions of one evaluation must "
                   "share one layout)");
    FT_CHECK_INPUT(!score_joints || q.joint_names == first.joint_names, q.name,
                   "joint layout differs from ", first.name);
    FT_ASSERT(mask.num_frames == q.num_frames && mask.num_markers == M, "mask does not fit ",
              q.name);
    const int J = q.num_joints();
    angles.assign(size_t(J), kNaN);
    method.reset(q);
    for (int64_t t = 0; t < q.num_frames; ++t) {
      const double* p = q.frame_p_W(t);
      const uint8_t* rv = q.frame_visible(t);
      bool any_hidden = false;
      for (int m = 0; m < M; ++m) {
        const bool hidden = mask.is_occluded(t, m);
        any_hidden = any_hidden || hidden;
        vis[m] = (rv[m] && !hidden) ? 1 : 0;
        for (int k = 0; k < 3; ++k) in[3 * m + k] = vis[m] ? p[3 * m + k] : kNaN;
        if (hidden && occlusion::ghost_position(mask, t, m, p, rv, &in[3 * m])) vis[m] = 1;
      }
      for (auto& v : out) v = kNaN;
      for (auto& a : angles) a = kNaN;
      method.step(q.time[t], in.data(), vis.data(), r.has_markers ? out.data() : nullptr,
                  r.has_joints ? angles.data() : nullptr);
      ++r.frames;

      if (r.has_markers && q.complete[size_t(t)]) {
        ++r.scored_frames;
        if (any_hidden) ++r.occluded_frames;
        for (int m = 0; m < M; ++m) {
          const bool hidden = mask.is_occluded(t, m);
          double e[3];
          bool finite = true;
          for (int k = 0; k < 3; ++k) {
            e[k] = out[3 * m + k] - p[3 * m + k];
            finite = finite && std::isfinite(e[k]);
          }
          if (hidden && options.keep_samples)
            r.hidden_errors.push_back(finite ? float(std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]))
                                             : std::numeric_limits<float>::quiet_NaN());
          if (!finite) {
            ++(hidden ? r.unpredicted_markers : r.unpredicted_visible);
            continue;
          }
          r.all.add(e);
          if (!hidden) continue;
          r.occluded.add(e);
          r.per_marker[m].add(e);
          const float tso = mask.time_since_occlusion[size_t(t) * M + m];
          int bin = std::isfinite(tso) ? int(std::floor(double(tso) / options.tso_bin_s)) : 0;
          bin = std::min(std::max(bin, 0), bins - 1);
          r.by_time_since_occlusion[bin].add(e);
        }
      }
      if (score_joints && q.angles_valid[size_t(t)]) {
        const double* truth = q.angles.data() + size_t(t) * J;
        bool finite = true;
        for (int j = 0; j < J; ++j) finite = finite && std::isfinite(angles[j]);
        if (!finite) {
          ++r.unpredicted_joint_frames;
        } else {
          r.joints->add_frame(angles.data(), truth);
          if (any_hidden) r.joints_occluded_frames->add_frame(angles.data(), truth);
        }
      }
    }
  }
  r.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

void score_common_samples(std::vector<MethodResult>* results) {
  std::map<std::pair<int, std::string>, std::vector<MethodResult*>> groups;
  for (MethodResult& r : *results)
    if (r.has_markers && !(r.hidden_errors.empty() && r.occluded.count() + r.unpredicted_markers > 0))
      groups[{r.dataset, r.scenario}].push_back(&r);
  for (auto& [key, group] : groups) {
    const size_t n = group.front()->hidden_errors.size();
    bool same = true;
    for (const MethodResult* r : group) same = same && r->hidden_errors.size() == n;
    FT_ASSERT(same, "methods of scenario ", key.second, " scored different hidden samples");
    for (size_t i = 0; i < n; ++i) {
      bool all = true;
      for (const MethodResult* r : group) all = all && std::isfinite(r->hidden_errors[i]);
      if (!all) continue;
      for (MethodResult* r : group) r->common.add(double(r->hidden_errors[i]));
    }
    for (MethodResult* r : group) r->common_of = int64_t(n);
  }
  for (MethodResult& r : *results) std::vector<float>().swap(r.hidden_errors);
}

}  // namespace fingertrack::eval
