#pragma once
// Subjects: the base hand model scaled to a person's proportions (HandModel::with_shape),
// markers re-placed with a few millimetres of jitter at every session, and the glove's own
// skeleton (what the glove's software assumes), which differs from the subject's hand.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "fingertrack/hand/hand_model.h"
#include "fingertrack/sim/options.h"
#include "fingertrack/sim/random.h"

namespace fingertrack::sim {

hand::HandShape subject_shape(const SubjectOptions& subject);
hand::HandShape glove_shape(const SubjectOptions& subject);

struct SubjectSession {
  std::string name;
  hand::HandModel hand;    // true proportions (hidden from the session file)
  hand::HandModel glove;   // the glove's skeleton
  std::vector<Eigen::Vector3d> marker_offsets_B;  // this session's marker placement
};

// Throws InputError(where, ...) when the shape is invalid for the model.
SubjectSession make_subject_session(const hand::HandModel& base, const SubjectOptions& subject,
                                    Rng& placement_rng, const std::string& where);

}  // namespace fingertrack::sim
