#include "fingertrack/sim/clip_player.h"

#include <algorithm>
#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/core/units.h"
#include "fingertrack/io/motion_file.h"
#include "fingertrack/sim/replay.h"

namespace fingertrack::sim {

MappedAngles load_motion_clip(const std::string& path, const hand::HandModel& model) {
  const io::MotionClip c = io::read_motion_file(path);
  const std::vector<int> cols = io::motion_joint_columns(c, model.joint_names(), path);
  FT_CHECK_INPUT(c.num_frames >= 1, path, "dataset /angles: no frames to play");
  const size_t Jc = size_t(c.num_joints()), J = size_t(model.num_dofs());
  MappedAngles out;
  out.fps = c.fps;
  const double t0 = c.time.front(), t1 = c.time.back();
  out.num_frames = int64_t(std::floor((t1 - t0) * c.fps + 1e-9)) + 1;
  out.angles.assign(size_t(out.num_frames) * J, 0.0);
  const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits();
  size_t k = 0;  // source frame at or before t
  for (int64_t f = 0; f < out.num_frames; ++f) {
    const double t = t0 + double(f) / c.fps;
    while (k + 1 < c.time.size() && c.time[k + 1] <= t) ++k;
    const size_t k1 = std::min(k + 1, c.time.size() - 1);
    const double a = k1 == k ? 0.0 : std::clamp((t - c.time[k]) / (c.time[k1] - c.time[k]), 0.0, 1.0);
    for (size_t j = 0; j < J; ++j) {
      const size_t col = size_t(cols[j]);
      double v = (1.0 - a) * c.angles[k * Jc + col] + a * c.angles[k1 * Jc + col];
      if (v < lo[Eigen::Index(j)] || v > hi[Eigen::Index(j)]) {
        ++out.clamped_values;
        v = std::clamp(v, lo[Eigen::Index(j)], hi[Eigen::Index(j)]);
      }
      out.angles[size_t(f) * J + j] = v;
    }
  }
  return out;
}

ClipPlayer::ClipPlayer(const MappedAngles& clip, const hand::HandModel& model, const MotionSourceOptions& o, double fps,
                       uint64_t seed)
    : clip_(clip), J_(model.num_dofs()), dt_(1.0 / fps) {
  FT_ASSERT(clip.num_frames >= 1 && clip.fps > 0.0, "clip needs frames and a rate");
  FT_ASSERT(int64_t(clip.angles.size()) == clip.num_frames * J_, "clip angle table size");
  Rng rng(seed);
  pos_s_ = rng.uniform(0.0, 2.0 * double(clip.num_frames) / clip.fps);  // anywhere in the ping-pong
  speed_ = rng.uniform(o.time_warp.lo, o.time_warp.hi);
  wobble_ = o.warp_wobble;
  wobble_hz_ = rng.uniform(0.1, 0.3);
  wobble_phase_ = rng.uniform(0.0, 2.0 * core::kPi);
  offset_.resize(size_t(J_));
  for (double& v : offset_) v = rng.normal(0.0, o.noise_deg * core::kRadPerDeg);
  const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits();
  lower_.assign(lo.data(), lo.data() + J_);
  upper_.assign(hi.data(), hi.data() + J_);
}

void ClipPlayer::next(double* q) {
  sample_ping_pong(clip_.angles.data(), clip_.num_frames, J_, clip_.fps, pos_s_, q);
  for (int d = 0; d < J_; ++d) q[d] = std::clamp(q[d] + offset_[size_t(d)], lower_[size_t(d)], upper_[size_t(d)]);
  const double speed = speed_ * (1.0 + wobble_ * std::sin(2.0 * core::kPi * wobble_hz_ * t_ + wobble_phase_));
  pos_s_ += speed * dt_;
  t_ += dt_;
}

}  // namespace fingertrack::sim
