#include "fingertrack/sim/subjects.h"

#include "fingertrack/core/units.h"

namespace fingertrack::sim {

hand::HandShape subject_shape(const SubjectOptions& s) {
  hand::HandShape h;
  h.length_scale = s.length_scale;
  h.width_scale = s.width_scale;
  h.finger_scale = s.finger_scale;
  return h;
}

hand::HandShape glove_shape(const SubjectOptions& s) {
  hand::HandShape h;
  h.length_scale = s.glove_length_scale;
  h.width_scale = s.glove_width_scale;
  return h;
}

SubjectSession make_subject_session(const hand::HandModel& base, const SubjectOptions& subject,
                                    Rng& placement_rng, const std::string& where) {
  const hand::HandShape shape = subject_shape(subject);
  shape.validate(where + ": subject " + subject.name);
  const hand::HandShape gshape = glove_shape(subject);
  gshape.validate(where + ": subject " + subject.name + " glove");
  SubjectSession out{subject.name, base.with_shape(shape), base.with_shape(gshape), {}};
  const double jitter = subject.marker_jitter_mm / core::kMmPerM;
  for (const hand::MarkerSpec& m : out.hand.markers()) {
    const Eigen::Vector3d d(placement_rng.normal(), placement_rng.normal(), placement_rng.normal());
    out.marker_offsets_B.push_back(m.p_BM + jitter * d);
  }
  return out;
}

}  // namespace fingertrack::sim
