#pragma once
// The reference system's pretrained models (shared/data/pavllo2018: the authors' Keras
// models in their own binary layout, plus the glove template hand.csv) converted into a
// ModelBundle, so the runtime, the benchmarks and the evaluation can use them like any export.
#include <string>
#include <vector>

#include "fingertrack/runtime/model_bundle.h"

namespace fingertrack::runtime {

// One network file: int32 layer count; per layer int32 type (0 = Dense), int32 activation
// (0 = relu, 1 = linear), weights int32 [in, out] + float32 row-major, bias int32 [out] +
// float32 (little-endian). Throws InputError(path, ...) naming the layer and the problem.
Mlp read_reference_mlp(const std::string& path);

struct ReferenceTemplate {
  std::vector<std::string> marker_names;
  Eigen::Matrix3Xf p_H;               // marker.pos columns, metres, wrist frame
  std::vector<int> alignment_markers;  // rows with alignment = 1
};
// hand.csv: marker, marker.pos.{x,y,z}, joint, joint.pos.{x,y,z}, alignment.
ReferenceTemplate read_reference_template(const std::string& path);

// The 26 outputs of the reference joint model, in its order (DESIGN/data README):
// index1.{x,y,z}, index2.y, index3.y, middle1..., pinky1..., ring1..., thumb1.{x,y,z},
// thumb2.{x,y}, thumb3.x.
std::vector<std::string> reference_joint_names();

// dir holds marker_model.bin, joint_model.bin and hand.csv. The joint outputs (angle / 180
// degrees) are turned into radians by the bundle's output normalization (std = pi).
// hand_model_text (optional, e.g. configs/hand/pavllo2018.toml): stored in the bundle for
// post-processing and BVH; when given it is parsed and must list the same markers and joint
// angles in the same order (InputError naming hand_model_source otherwise).
ModelBundle load_reference_model(const std::string& dir, const std::string& hand_model_text = "",
                                 const std::string& hand_model_source = "hand model");

}  // namespace fingertrack::runtime
