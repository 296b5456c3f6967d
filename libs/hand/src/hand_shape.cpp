// Subject proportions (HandShape) applied to a model; the geometry rule is documented at
// HandShape in hand_model.h.
#include <cmath>
#include <set>

#include "fingertrack/core/error.h"
#include "fingertrack/hand/hand_model.h"

namespace fingertrack::hand {
namespace {

constexpr double kMinScale = 0.5, kMaxScale = 2.0;

void check_scale(double v, const std::string& where, const std::string& field) {
  FT_CHECK_INPUT(std::isfinite(v) && v > kMinScale && v < kMaxScale, where, "hand shape: ",
                 field, " = ", v, " is outside (", kMinScale, ", ", kMaxScale, ")");
}

// Palm rule: length and width components scaled, the thickness component kept.
Eigen::Vector3d scale_palm(const Eigen::Vector3d& v, const Eigen::Vector3d& L,
                           const Eigen::Vector3d& W, double length_scale, double width_scale) {
  const double l = v.dot(L), w = v.dot(W);
  return v + (length_scale - 1.0) * l * L + (width_scale - 1.0) * w * W;
}

}  // namespace

void HandShape::validate(const std::string& where) const {
  check_scale(length_scale, where, "length_scale");
  check_scale(width_scale, where, "width_scale");
  static const std::set<std::string> kNames = {"thumb", "index", "middle", "ring", "pinky"};
  for (const auto& [finger, scale] : finger_scale) {
    FT_CHECK_INPUT(kNames.count(finger), where, "hand shape: finger_scale names '", finger,
                   "', expected one of thumb, index, middle, ring, pinky");
    check_scale(scale, where, "finger_scale[" + finger + "]");
  }
}

HandModel HandModel::with_shape(const HandShape& shape) const {
  shape.validate("hand model '" + name_ + "'");
  HandModel out = *this;
  const Eigen::Vector3d& L = length_axis_H_;
  const Eigen::Vector3d& W = width_axis_H_;
  for (BoneSpec& bone : out.bones_) {
    if (bone.parent < 0) continue;
    if (out.bones_[bone.parent].parent < 0) {
      bone.offset_P = scale_palm(bone.offset_P, L, W, shape.length_scale, shape.width_scale);
    } else {
      auto it = shape.finger_scale.find(bone.finger);
      const double f = it == shape.finger_scale.end() ? 1.0 : it->second;
      bone.offset_P *= shape.length_scale * f;
    }
    bone.radius *= shape.width_scale;
  }
  for (MarkerSpec& m : out.markers_) {
    if (out.bones_[m.bone].parent < 0)
      m.p_BM = scale_palm(m.p_BM, L, W, shape.length_scale, shape.width_scale);
  }
  out.shape_.length_scale = shape_.length_scale * shape.length_scale;
  out.shape_.width_scale = shape_.width_scale * shape.width_scale;
  for (const auto& [finger, scale] : shape.finger_scale) {
    auto it = out.shape_.finger_scale.find(finger);
    if (it == out.shape_.finger_scale.end())
      out.shape_.finger_scale[finger] = scale;
    else
      it->second *= scale;
  }
  return out;
}

}  // namespace fingertrack::hand
