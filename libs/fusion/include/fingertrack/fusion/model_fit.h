#pragma once
// `fingertrack model fit`: a subject's hand model from recorded frames. The session's
// calibration (calibration.h: bone-length scales, each marker's place on its bone, glove
// mountings, over well-spread frames) applied to a template model and written as a hand
// model TOML (hand/model_toml.h) that HandModel::load reads back to the calibrated
// geometry. No second calibration: this only saves what `fuse` estimates per take.
#include <string>

#include "fingertrack/fusion/calibration.h"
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

struct ModelFit {
  CalibrationResult calibration;
  std::string toml;         // the fitted model
  HandModel model;          // toml loaded back
  std::string to_text() const;  // scales, marker moves, residual before / after
};

// Throws InputError(where, ...) when the calibration cannot run (too few good frames) or
// puts a scale on its bound (markers that do not fit the template: units, mapping, model).
ModelFit fit_hand_model(const Session& session, const HandModel& template_model, const ModelFitOptions& options,
                        const std::string& where);

}  // namespace fingertrack::fusion
