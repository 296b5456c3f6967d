#pragma once
// Joint baseline: markers-only inverse kinematics (libs/fusion's per-frame Ceres tracker
// without the glove) on the same occluded input the networks get. Per session the subject is
// first calibrated markers-only on the session's recorded complete frames (as a capture
// calibrates a subject before tracking); then the stream is solved causally, warm-started
// from the previous frame. Frames before a root pose could be found (fewer than 3 visible
// alignment markers) have no estimate (NaN, counted as unpredicted).
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "fingertrack/eval/runner.h"
#include "fingertrack/fusion/geometry.h"
#include "fingertrack/fusion/options.h"
#include "fingertrack/hand/hand_model.h"

namespace fingertrack::fusion {
class FrameSolver;
}  // namespace fingertrack::fusion

namespace fingertrack::eval {

// Calibrations depend only on a session's recorded markers: shared by the IK runs of every
// scenario (thread-safe).
struct IkCalibrationCache {
  std::mutex mu;
  std::map<std::string, std::pair<fusion::HandGeometry, std::string>> by_session;
};

struct IkMethodOptions {
  bool calibrate = true;          // markers-only subject calibration per session first
  fusion::FusionOptions fusion;   // solver settings (defaults of fuse)
  std::shared_ptr<IkCalibrationCache> cache;  // optional
};

class IkMethod final : public StreamMethod {
 public:
  // The hand model must list the sequences' markers and joint angles.
  IkMethod(hand::HandModel model, IkMethodOptions options, std::string label = "markers-only-ik");
  ~IkMethod() override;
  std::string name() const override { return label_; }
  bool outputs_markers() const override { return false; }
  bool outputs_joints() const override { return true; }
  void reset(const EvalSequence& sequence) override;
  void step(double t, const double* p_W, const uint8_t* visible, double* out_p_W,
            double* out_angles) override;

  // One line per session: how it was calibrated.
  const std::vector<std::string>& notes() const { return notes_; }

 private:
  hand::HandModel model_;
  IkMethodOptions options_;
  std::string label_;
  std::unique_ptr<fusion::HandGeometry> geometry_;
  std::unique_ptr<fusion::FrameSolver> tracker_;
  bool started_ = false;
  double fps_ = 60.0;
  std::vector<int> marker_from_model_;  // sequence marker index per model marker
  std::vector<int> joint_to_model_;     // model dof per sequence joint
  std::vector<double> p_;               // model-order positions
  std::vector<uint8_t> vis_;
  std::vector<std::string> notes_;
};

}  // namespace fingertrack::eval
