#pragma once
// `fingertrack model fit`: a subject's hand model from recorded frames. The session's
// calibration (calibration.h: bone-length scales, each marker's place on its bone, glove
// mountings, over well-spread frames) applied to a template model and written as a hand
// model TOML (hand/model_toml.h) that HandModel::load reads back to the calibrated
// geometry. No second calibration: this only saves what `fuse` estimates per take.
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/fusion/calibration.h"
#include "fingertrack/fusion/geometry.h"
#include "fingertrack/fusion/input.h"
#include "fingertrack/fusion/options.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/session.h"

namespace fingertrack::fusion {

struct ModelFitOptions {
  FusionOptions fusion;     // its calibration options (scale mode, frames, priors) are used
  std::string name;         // the fitted model's name; "" = "<template>-<subject>"
  std::string source;       // what it was fitted to, for the file's header comment
  void validate() const;    // fusion.validate(), calibration enabled, name without quotes
};

// Which hand the recording shows, against the template: markers-only inverse kinematics of
// the template and of its mirror image (hand/mirror.h), each with its own rest geometry, on
// up to kHandednessFrames of the calibration's well-spread frames.
struct HandednessTest {
  int frames = 0;                 // frames both were solved on (0: not tested)
  double template_rms_m = 0.0;    // median marker RMS over those frames
  double mirror_rms_m = 0.0;
  // The mirror fitting at this fraction of the template's RMS or better means the recording
  // is of the other hand; within [kRefuseRatio, kUnclearRatio] the fit warns that the markers
  // hardly tell the hands apart. Measured (docs/results/observability.md): mirror / template
  // 6.5 on a simulated take of the template's hand, 2.2 on the real Qualisys take with its
  // rough template (8.6 vs 18.7 mm), so 0.15 and 0.46 when the hands are swapped.
  static constexpr double kRefuseRatio = 0.7, kUnclearRatio = 1.4;
  bool other_hand() const { return frames > 0 && mirror_rms_m < kRefuseRatio * template_rms_m; }
  bool unclear() const { return frames > 0 && !other_hand() && mirror_rms_m < kUnclearRatio * template_rms_m; }
};
constexpr int kHandednessFrames = 12;

HandednessTest test_handedness(const FusionInput& in, const hand::HandModel& template_model, const FusionOptions& options);

// Frames that show a flat hand (the model's rest pose): the alignment markers give the root
// pose, and the markers on the fingers other than the thumb (every non-root marker when there
// are none) lie within kFlatHandRmsM RMS of their rest positions in `geometry`. The thumb is
// left out: a relaxed flat hand rarely holds the thumb where the model's rest pose has it.
// *evaluable: frames where those markers and the alignment markers are all visible;
// *closest_rms_m: the smallest of those frames' RMS (infinity without any).
constexpr double kFlatHandRmsM = 0.010;
int64_t count_flat_hand_frames(const FusionInput& in, const hand::HandModel& model, const HandGeometry& geometry,
                               int64_t* evaluable = nullptr, double* closest_rms_m = nullptr);

struct ModelFit {
  CalibrationResult calibration;
  std::string toml;         // the fitted model
  hand::HandModel model;          // toml loaded back
  HandednessTest handedness;
  bool declared_pose = false;     // the recording declared a calibration pose (--calibration-pose)
  int64_t flat_hand_frames = 0;   // count_flat_hand_frames with the fitted geometry
  int64_t evaluable_frames = 0;
  double closest_flat_rms_m = 0.0;  // the frame nearest to a flat hand
  // What to look at before using the model: no flat-hand frame (the marker placement trades
  // against joint angles), and the fitted model's check_hand_model warnings with remedies.
  std::vector<std::string> warnings;
  std::string to_text() const;  // scales, marker moves, residual before / after, handedness
};

// Throws InputError(where, ...) when the calibration cannot run (too few good frames), puts a
// scale on its bound (markers that do not fit the template: units, mapping, model), or when
// the recording is of the other hand than the template (HandednessTest::other_hand).
ModelFit fit_hand_model(const io::Session& session, const hand::HandModel& template_model, const ModelFitOptions& options,
                        const std::string& where);

}  // namespace fingertrack::fusion
