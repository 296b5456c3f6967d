#include "fingertrack/sim/simulator.h"

#include <algorithm>
#include <chrono>
#include <ctime>

#include <time.h>

#include "fingertrack/core/error.h"
#include "fingertrack/core/hash.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/io/bvh.h"

namespace fingertrack::sim {
namespace {

// Random streams of one session.
enum Stream : uint64_t { kMotion = 1, kWrist = 2, kOptics = 3, kImu = 4, kPlacement = 5, kReplay = 6,
               kSource = 7 };

// CPU time of the calling thread (sessions run in parallel threads).
SimOptions validated(SimOptions o) {
  o.validate();
  return o;
}

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

}  // namespace

Simulator::Simulator(SimOptions options)
    : options_(validated(std::move(options))),
      base_(hand::HandModel::load(options_.hand_model_path)),
      axes_(hand_axes(base_, axis_from_name(options_.motion.flexion_axis))) {
  const MotionOptions& m = options_.motion;
  try {
    motion_limits(base_, m);  // the patterns, checked before any session runs
  } catch (const core::InputError& e) {
    throw core::InputError(options_.source, e.what());
  }
  if (m.replay_bvh.empty()) {
    if (!m.gestures_path.empty()) gestures_ = load_gestures(m.gestures_path, base_, m);
    for (const MotionSourceOptions& so : m.sources)
      source_clips_.push_back(so.kind == "file" ? load_motion_clip(so.path, base_) : MappedAngles{});
  } else {
    const ReplayMapping mapping = load_replay_mapping(m.replay_mapping);
    io::BvhReadOptions bvh;
    bvh.metres_per_unit = m.replay_metres_per_unit;
    for (const std::string& f : m.replay_bvh) {
      MappedAngles a = map_angles(angle_table_from_glove(io::read_bvh(f, bvh)), mapping, base_);
      if (a.num_frames < 1) throw core::InputError(f, "BVH file has no frames to replay");
      replays_.push_back(std::move(a));
    }
  }
  for (const SubjectOptions& s : options_.subjects) {
    subject_shape(s).validate(options_.source + ": subjects '" + s.name + "'");
    glove_shape(s).validate(options_.source + ": subjects '" + s.name + "' glove");
  }
}

int Simulator::session_source(const SessionPlan& plan) const {
  const auto& sources = options_.motion.sources;
  if (sources.empty()) return -1;
  auto eligible = [&](const MotionSourceOptions& so) {
    return so.splits.empty() || std::find(so.splits.begin(), so.splits.end(), plan.split) != so.splits.end();
  };
  double total = 0.0;
  int last = -1;
  for (size_t i = 0; i < sources.size(); ++i)
    if (eligible(sources[i])) {
      total += sources[i].weight;
      last = int(i);
    }
  if (last < 0) return -1;
  Rng pick(core::mix_seeds(session_seed(plan.index), kSource));
  double u = pick.uniform(0.0, total);
  for (size_t i = 0; i < sources.size(); ++i) {
    if (!eligible(sources[i])) continue;
    u -= sources[i].weight;
    if (u < 0.0) return int(i);
  }
  return last;
}

bool Simulator::session_uses_generator(const SessionPlan& plan) const {
  if (!replays_.empty()) return false;
  const int k = session_source(plan);
  return k < 0 || options_.motion.sources[size_t(k)].kind == "generator";
}

uint64_t Simulator::subject_seed(const std::string& subject) const {
  // FNV-1a of the name: stable across runs. Its start value is the standard offset basis
  // without its last digit; kept, since it fixes every simulated subject's seed.
  constexpr uint64_t kStart = 1469598103934665603ull;
  return core::mix_seeds(core::mix_seed(options_.seed) ^ 0xA5A5A5A5u, core::fnv1a64(subject, kStart));
}

SessionSimulator::SessionSimulator(const Simulator& sim, const SessionPlan& plan)
    : sim_(sim),
      subject_([&] {
        const SubjectOptions* s = sim.options().subject(plan.subject);
        if (!s) throw core::InputError(sim.options().source, "subject '" + plan.subject + "' is not defined");
        Rng placement(core::mix_seeds(sim.session_seed(plan.index), kPlacement));
        return make_subject_session(sim.base_model(), *s, placement, sim.options().source);
      }()),
      optics_rng_(core::mix_seeds(sim.session_seed(plan.index), kOptics)),
      imu_rng_(core::mix_seeds(sim.session_seed(plan.index), kImu)),
      hand_data_(subject_.hand.make_data()),
      glove_data_(subject_.glove.make_data()),
      dt_(1.0 / sim.options().fps) {
  const SimOptions& o = sim.options();
  const uint64_t seed = sim.session_seed(plan.index);
  const int source = sim.session_source(plan);
  if (source >= 0 && !sim.session_uses_generator(plan)) {
    motion_ = std::make_unique<ClipPlayer>(sim.source_clips()[size_t(source)], subject_.hand,
                                           o.motion.sources[size_t(source)], o.fps, core::mix_seeds(seed, kReplay));
  } else if (!sim.replays().empty()) {
    const MappedAngles& r = sim.replays()[size_t(plan.index) % sim.replays().size()];
    Rng start(core::mix_seeds(seed, kReplay));
    motion_ = std::make_unique<ReplaySource>(r, subject_.hand.num_dofs(), o.fps,
                                             start.uniform(0.0, double(r.num_frames) / r.fps));
  } else {
    auto gen = std::make_unique<MotionGenerator>(subject_.hand, o.motion, sim.gestures(), o.fps,
                                                 core::mix_seeds(seed, kMotion));
    generator_ = gen.get();
    motion_ = std::move(gen);
  }
  wrist_ = std::make_unique<WristTrajectory>(o.wrist, sim.axes(), core::mix_seeds(seed, kWrist));
  optics_ = std::make_unique<OpticalModel>(subject_.hand, sim.axes(), o.optics, o.cameras, o.fps,
                                           subject_.marker_offsets_B);
  Rng subject_rng(sim.subject_seed(plan.subject));
  const SubjectOptions* s = o.subject(plan.subject);
  inertial_ = std::make_unique<InertialModel>(subject_.glove, o.imu, o.fps,
                                              s->glove_misalignment_deg, subject_rng, imu_rng_);
  angles_.assign(size_t(num_dofs()), 0.0);
  p_scratch_.assign(size_t(3 * num_markers()), 0.0f);
  q_scratch_.assign(size_t(4 * num_sensors()), 0.0f);
}

const std::string& SessionSimulator::motion_label() const {
  static const std::string replay = "replay";
  return generator_ ? generator_->label() : replay;
}

void SessionSimulator::step(float* p_W, uint8_t* visible, float* q_WS, double* angles,
                            Eigen::Isometry3d* X_WH) {
  motion_->next(angles_.data());
  const Eigen::Isometry3d X = wrist_->next(dt_);
  subject_.hand.forward_kinematics(X, angles_.data(), &hand_data_);
  subject_.glove.forward_kinematics(X, angles_.data(), &glove_data_);
  optics_->observe(hand_data_, optics_rng_, p_W ? p_W : p_scratch_.data(), visible);
  inertial_->observe(glove_data_, imu_rng_, q_WS ? q_WS : q_scratch_.data());
  if (angles) std::copy(angles_.begin(), angles_.end(), angles);
  if (X_WH) *X_WH = X;
}

SimulatedSession simulate_session(const Simulator& sim, const SessionPlan& plan,
                                  const std::string& created_by,
                                  const std::function<void(int64_t)>& progress) {
  FT_ASSERT(plan.num_frames > 0, "session ", plan.session, " has no frames");
  const hand::HandModel& base = sim.base_model();
  SimulatedSession out;
  io::Session& s = out.session;
  s.subject = plan.subject;
  s.session = plan.session;
  s.hand = base.hand_side();
  s.fps = sim.options().fps;
  s.source = io::SessionSource::kSimulated;
  s.marker_names = base.marker_names();
  s.sensor_names = base.sensor_names();
  s.joint_names = base.joint_names();
  s.hand_model = base.config_text();  // the base model: true proportions stay hidden
  s.created_by = created_by;
  const int64_t T = plan.num_frames;
  s.resize(T);
  const double pose_s = sim.options().motion.calibration_pose_s;
  if (sim.session_uses_generator(plan) && pose_s > 0.0 && double(T) / s.fps > pose_s) {
    s.calibration_pose_begin_s = 0.0;
    s.calibration_pose_end_s = pose_s;
  }
  const int M = s.num_markers(), S = s.num_sensors(), J = s.num_joints();
  s.truth_angles.assign(size_t(T * J), 0.0f);
  s.truth_X_WH.assign(size_t(T * 7), 0.0f);
  out.heading_rad.assign(size_t(T * S), 0.0f);

  SessionSimulator frames(sim, plan);
  FT_ASSERT(frames.num_markers() == M && frames.num_sensors() == S && frames.num_dofs() == J,
            "subject model layout differs from the base model");
  out.shape = frames.subject().hand.shape();
  out.marker_offsets_B = frames.subject().marker_offsets_B;
  out.mount_error = frames.inertial().mount_error();
  std::vector<double> q(static_cast<size_t>(J), 0.0);
  Eigen::Isometry3d X;
  const double t0 = cpu_seconds();
  int64_t reported = 0;
  for (int64_t t = 0; t < T; ++t) {
    frames.step(s.markers_p_W.data() + t * M * 3, s.markers_visible.data() + t * M,
                s.imu_q_WS.data() + t * S * 4, q.data(), &X);
    for (int j = 0; j < J; ++j) s.truth_angles[size_t(t * J + j)] = float(q[size_t(j)]);
    core::pose_to_array7(X, s.truth_X_WH.data() + t * 7);
    for (int k = 0; k < S; ++k) out.heading_rad[size_t(t * S + k)] = float(frames.inertial().heading_rad(k));
    if (progress && (t + 1 - reported >= 4096 || t + 1 == T)) {
      progress(t + 1 - reported);
      reported = t + 1;
    }
  }
  out.frame_loop_s = cpu_seconds() - t0;
  return out;
}

}  // namespace fingertrack::sim
