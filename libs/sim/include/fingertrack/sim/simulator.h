#pragma once
// One simulated capture session: finger motion (gestures / random / replay) + wrist
// trajectory -> forward kinematics of the subject's hand and of the glove's skeleton ->
// optical model (markers, visibility) and inertial model (glove orientations) -> a Session
// with truth. Everything follows from (seed, session index): the same plan gives the same
// bytes whatever thread runs it.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/session.h"
#include "fingertrack/sim/gestures.h"
#include "fingertrack/sim/clip_player.h"
#include "fingertrack/sim/hand_axes.h"
#include "fingertrack/sim/inertial.h"
#include "fingertrack/sim/motion.h"
#include "fingertrack/sim/optics.h"
#include "fingertrack/sim/options.h"
#include "fingertrack/sim/replay.h"
#include "fingertrack/sim/subjects.h"
#include "fingertrack/sim/wrist.h"

namespace fingertrack::sim {

struct SessionPlan {
  std::string subject;   // "S1"
  std::string session;   // "S1_01"
  std::string split;     // "train" / "val" / "test"
  int index = 0;         // position in the dataset: selects the random streams
  int64_t num_frames = 0;
};

// The loaded scenario: base hand model, gesture library, replay data. Immutable and
// shared by all sessions (and threads).
class Simulator {
 public:
  explicit Simulator(SimOptions options);
  const SimOptions& options() const { return options_; }
  const hand::HandModel& base_model() const { return base_; }
  const HandAxes& axes() const { return axes_; }
  const GestureLibrary* gestures() const { return gestures_.gestures.empty() ? nullptr : &gestures_; }
  const std::vector<MappedAngles>& replays() const { return replays_; }
  // Per [[motion.sources]] entry: its clip (empty for the generator).
  const std::vector<MappedAngles>& source_clips() const { return source_clips_; }
  // The [[motion.sources]] entry a session plays (-1: no source for its split, the
  // generator or the BVH replay as before). Drawn by weight among the sources of the
  // session's split, from the session's own random stream.
  int session_source(const SessionPlan& plan) const;
  // Whether a session's motion comes from the generator (the calibration pose, labels).
  bool session_uses_generator(const SessionPlan& plan) const;
  // Seed of a subject's constant traits (glove fit), independent of the sessions.
  uint64_t subject_seed(const std::string& subject) const;
  uint64_t session_seed(int index) const { return core::mix_seeds(options_.seed, uint64_t(index)); }

 private:
  SimOptions options_;
  hand::HandModel base_;
  HandAxes axes_;
  GestureLibrary gestures_;
  std::vector<MappedAngles> replays_;
  std::vector<MappedAngles> source_clips_;
};

// Frame-by-frame simulation of one session (what simulate_session loops over; the
// benchmark drives it directly). No heap allocation per frame.
class SessionSimulator {
 public:
  SessionSimulator(const Simulator& sim, const SessionPlan& plan);
  int num_markers() const { return subject_.hand.num_markers(); }
  int num_sensors() const { return subject_.glove.num_sensors(); }
  int num_dofs() const { return subject_.hand.num_dofs(); }
  // One frame: p_W (3 M floats, NaN where missing), visible (M), q_WS (4 S floats),
  // angles (J doubles, radians), X_WH. Any output pointer may be null except visible.
  void step(float* p_W, uint8_t* visible, float* q_WS, double* angles, Eigen::Isometry3d* X_WH);

  const SubjectSession& subject() const { return subject_; }
  const hand::HandData& hand_data() const { return hand_data_; }   // last frame's FK
  const OpticalModel& optics() const { return *optics_; }
  const InertialModel& inertial() const { return *inertial_; }
  const std::string& motion_label() const;

 private:
  const Simulator& sim_;
  SubjectSession subject_;
  Rng optics_rng_, imu_rng_;
  std::unique_ptr<AngleGenerator> motion_;
  MotionGenerator* generator_ = nullptr;  // motion_ when synthetic
  std::unique_ptr<WristTrajectory> wrist_;
  std::unique_ptr<OpticalModel> optics_;
  std::unique_ptr<InertialModel> inertial_;
  hand::HandData hand_data_, glove_data_;
  std::vector<double> angles_;
  std::vector<float> p_scratch_, q_scratch_;
  double dt_;
};

struct SimulatedSession {
  io::Session session;
  // Hidden truth for tests / diagnostics (not in the file).
  hand::HandShape shape;
  std::vector<Eigen::Vector3d> marker_offsets_B;
  std::vector<Eigen::Quaterniond> mount_error;  // per sensor
  std::vector<float> heading_rad;               // [T, S] heading error of each sensor
  double frame_loop_s = 0.0;                    // CPU time of the frame loop
};

// created_by: the attribute written ("fingertrack <version>").
// progress(frames_done_since_last_call) is called every few thousand frames.
SimulatedSession simulate_session(const Simulator& sim, const SessionPlan& plan,
                                  const std::string& created_by,
                                  const std::function<void(int64_t)>& progress = {});

}  // namespace fingertrack::sim
