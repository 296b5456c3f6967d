#pragma once
// Forward kinematics templated on the scalar, for Ceres autodiff (T = ceres::Jet) and for
// plain double. The same conventions as HandModel::forward_kinematics (hand_model.h):
//   R_WB = R_WP * R_PB_rest * R_{axis0}(q0) * R_{axis1}(q1) * ...
//   p_WB = p_WP + R_WP * (scale_B * offset_P)
//   p_WM = p_WB + R_WB * p_BM,     R_WS = R_WB * R_BS [* exp(mount correction)]
// Nothing here allocates: outputs go to caller buffers, and scratch lives on the stack in
// arrays bounded by kMaxKinematicBones (HandModel::load refuses larger models). The
// scratch is 2 * kMaxKinematicBones * 12 scalars reserved, of which only num_bones are
// constructed: about 300 KB reserved for a Jet with 100 derivatives, so a stack of
// 1 MB or more is expected.
//
// Requirements on T (ceres::Jet and double meet them; no Eigen NumTraits needed):
// constructible from double; T+T, T-T, unary -T, T*T, T/T, T*double; sin, cos, sqrt found
// by ADL or in std; T > T comparison.
#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <new>

#include "fingertrack/core/error.h"
#include "fingertrack/hand/hand_model.h"

namespace fingertrack::hand {

// Most bones the templated kinematics accept (a hand with metacarpal bones has 26).
constexpr int kMaxKinematicBones = 32;

template <typename T>
using Mat3T = Eigen::Matrix<T, 3, 3>;
template <typename T>
using Vec3T = Eigen::Matrix<T, 3, 1>;

// Rotation vector (axis * angle, 3 values) to matrix. Below 1e-6 rad it is the first-order
// I + [w]x, whose value and derivative at 0 are exact (what autodiff needs there).
template <typename T>
Mat3T<T> rotvec_to_matrix(const T* w) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
  Mat3T<T> R;
  if (theta2 > T(1e-12)) {
    const T theta = sqrt(theta2);
    const T kx = w[0] / theta, ky = w[1] / theta, kz = w[2] / theta;
    const T c = cos(theta), s = sin(theta), v = T(1.0) - c;
    R(0, 0) = c + kx * kx * v;
    R(0, 1) = kx * ky * v - kz * s;
    R(0, 2) = kx * kz * v + ky * s;
    R(1, 0) = ky * kx * v + kz * s;
    R(1, 1) = c + ky * ky * v;
    R(1, 2) = ky * kz * v - kx * s;
    R(2, 0) = kz * kx * v - ky * s;
    R(2, 1) = kz * ky * v + kx * s;
    R(2, 2) = c + kz * kz * v;
  } else {
    const T one(1.0);
    R(0, 0) = one;   R(0, 1) = -w[2]; R(0, 2) = w[1];
    R(1, 0) = w[2];  R(1, 1) = one;   R(1, 2) = -w[0];
    R(2, 0) = -w[1]; R(2, 1) = w[0];  R(2, 2) = one;
  }
  return R;
}

namespace kin_detail {

// Up to N objects on the stack; only the first n are constructed, so a large Jet type
// costs stack space but no zeroing of unused slots.
template <typename U, int N>
class StackArray {
 public:
  explicit StackArray(int n) : n_(n) {
    FT_ASSERT(n >= 0 && n <= N, "StackArray: ", n, " elements exceed the bound ", N);
    for (int i = 0; i < n_; ++i) new (slot(i)) U();
  }
  ~StackArray() {
    for (int i = 0; i < n_; ++i) data()[i].~U();
  }
  StackArray(const StackArray&) = delete;
  StackArray& operator=(const StackArray&) = delete;
  U* data() { return std::launder(reinterpret_cast<U*>(buf_)); }

 private:
  void* slot(int i) { return buf_ + std::size_t(i) * sizeof(U); }
  int n_;
  alignas(U) unsigned char buf_[N * sizeof(U)];
};

}  // namespace kin_detail

// Building blocks, also used by the fusion costs (fusion/src/chain_cost.h).

// R <- R * R_axis(q): right-multiplying by a coordinate-axis rotation only mixes two
// columns, which is far cheaper than a 3x3 product when T is a Jet.
template <typename T>
void rotate_columns(Mat3T<T>& R, int axis, const T& q) {
  using std::cos;
  using std::sin;
  const T c = cos(q), s = sin(q);
  const int i = (axis + 1) % 3, j = (axis + 2) % 3;
  for (int r = 0; r < 3; ++r) {
    const T a = R(r, i), b = R(r, j);
    R(r, i) = c * a + s * b;
    R(r, j) = c * b - s * a;
  }
}

// A * B with B constant: T * double products only.
template <typename T>
Mat3T<T> mul_const(const Mat3T<T>& A, const Eigen::Matrix3d& B) {
  Mat3T<T> out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      out(r, c) = A(r, 0) * B(0, c) + A(r, 1) * B(1, c) + A(r, 2) * B(2, c);
  return out;
}

namespace kin_detail {

// A * B, written out so T needs no Eigen NumTraits.
template <typename T>
Mat3T<T> mul(const Mat3T<T>& A, const Mat3T<T>& B) {
  Mat3T<T> out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      out(r, c) = A(r, 0) * B(0, c) + A(r, 1) * B(1, c) + A(r, 2) * B(2, c);
  return out;
}

inline bool is_identity(const Eigen::Quaterniond& q) {
  return q.w() == 1.0 && q.x() == 0.0 && q.y() == 0.0 && q.z() == 0.0;
}

// R_WB from R_WP and q_B, the bone's own num_dofs angles.
template <typename T>
void own_bone_rotation(const HandModel& m, int b, const Mat3T<T>& R_WP, const T* q_B,
                       Mat3T<T>* R_WB) {
  const BoneSpec& bone = m.bones()[b];
  if (is_identity(bone.R_PB_rest)) {
    *R_WB = R_WP;
  } else {
    *R_WB = mul_const(R_WP, bone.R_PB_rest.toRotationMatrix());
  }
  for (int d = 0; d < bone.num_dofs; ++d)
    rotate_columns(*R_WB, m.dofs()[bone.first_dof + d].axis, q_B[d]);
}

// The same with the model's whole angle vector.
template <typename T>
void bone_rotation(const HandModel& m, int b, const Mat3T<T>& R_WP, const T* angles,
                   Mat3T<T>* R_WB) {
  own_bone_rotation(m, b, R_WP, angles + m.bones()[b].first_dof, R_WB);
}

}  // namespace kin_detail

// One bone's pose from its parent's (R_WP, p_WP), the step of bone_poses and
// chain_positions: p_WB = p_WP + R_WP * (scale * offset_P), R_WB as in the header comment.
// q_B: the bone's own num_dofs angles; scale: nullptr (1) or the factor on offset_P.
template <typename T>
void child_pose(const HandModel& m, int b, const Mat3T<T>& R_WP, const Vec3T<T>& p_WP,
                const T* q_B, const T* scale, Mat3T<T>* R_WB, Vec3T<T>* p_WB) {
  const Eigen::Vector3d& o = m.bones()[b].offset_P;
  for (int r = 0; r < 3; ++r) {
    const T d = R_WP(r, 0) * o.x() + R_WP(r, 1) * o.y() + R_WP(r, 2) * o.z();
    (*p_WB)(r) = scale ? p_WP(r) + d * *scale : p_WP(r) + d;
  }
  kin_detail::own_bone_rotation(m, b, R_WP, q_B, R_WB);
}

// World rotation of every bone (num_bones() entries in R_WB). angles: num_dofs() values.
template <typename T>
void bone_rotations(const HandModel& m, const Mat3T<T>& R_WH, const T* angles, Mat3T<T>* R_WB) {
  const auto& bones = m.bones();
  for (int b = 0; b < int(bones.size()); ++b) {
    if (bones[b].parent < 0) {
      R_WB[b] = R_WH;
    } else {
      kin_detail::bone_rotation(m, b, R_WB[bones[b].parent], angles, &R_WB[b]);
    }
  }
}

// World pose (rotation R_WB, joint position p_WB) of every bone: num_bones() entries each.
// bone_scales: nullptr, or one factor per bone multiplying its offset_P (root ignored).
template <typename T>
void bone_poses(const HandModel& m, const Mat3T<T>& R_WH, const Vec3T<T>& p_WH, const T* angles,
                const T* bone_scales, Mat3T<T>* R_WB, Vec3T<T>* p_WB) {
  const auto& bones = m.bones();
  for (int b = 0; b < int(bones.size()); ++b) {
    const BoneSpec& bone = bones[b];
    if (bone.parent < 0) {
      R_WB[b] = R_WH;
      p_WB[b] = p_WH;
      continue;
    }
    child_pose(m, b, R_WB[bone.parent], p_WB[bone.parent], angles + bone.first_dof,
               bone_scales ? bone_scales + b : nullptr, &R_WB[b], &p_WB[b]);
  }
}

// Joint positions p_WB (n entries) along a chain of n bones, each the parent of the next
// (a finger from its first joint to the tip), from the pose of the first one's parent.
// q: the chain bones' own angles one after the other (num_dofs of each, in chain order).
template <typename T>
void chain_positions(const HandModel& m, const int* bones, int n, const Mat3T<T>& R_WP,
                     const Vec3T<T>& p_WP, const T* q, Vec3T<T>* p_WB) {
  Mat3T<T> R = R_WP, R_next;
  for (int i = 0; i < n; ++i) {
    const int b = bones[i];
    FT_ASSERT(i == 0 || m.bones()[b].parent == bones[i - 1], "chain_positions: bone ",
              m.bones()[b].name, " is not a child of the one before it");
    child_pose(m, b, R, i ? p_WB[i - 1] : p_WP, q, static_cast<const T*>(nullptr), &R_next,
               &p_WB[i]);
    q += m.bones()[b].num_dofs;
    R = R_next;
  }
}

// World positions of all markers, p_WM[3 * i + k] for marker i, coordinate k.
// bone_scales: as in bone_poses. marker_offsets: nullptr, or 3 per marker replacing p_BM.
// R_WB: nullptr, or num_bones() entries that receive the bone rotations.
template <typename T>
void marker_positions(const HandModel& m, const Mat3T<T>& R_WH, const Vec3T<T>& p_WH,
                      const T* angles, const T* bone_scales, const T* marker_offsets, T* p_WM,
                      Mat3T<T>* R_WB = nullptr) {
  const int nb = m.num_bones();
  FT_ASSERT(nb <= kMaxKinematicBones, "hand model has ", nb, " bones, templated kinematics ",
            "support at most ", kMaxKinematicBones);
  kin_detail::StackArray<Vec3T<T>, kMaxKinematicBones> p_WB(nb);
  kin_detail::StackArray<Mat3T<T>, kMaxKinematicBones> R_scratch(R_WB ? 0 : nb);
  Mat3T<T>* R = R_WB ? R_WB : R_scratch.data();
  bone_poses(m, R_WH, p_WH, angles, bone_scales, R, p_WB.data());
  const auto& markers = m.markers();
  for (int i = 0; i < int(markers.size()); ++i) {
    const int b = markers[i].bone;
    const Mat3T<T>& Rb = R[b];
    const Vec3T<T>& pb = p_WB.data()[b];
    if (marker_offsets) {
      const T* o = marker_offsets + 3 * i;
      for (int r = 0; r < 3; ++r)
        p_WM[3 * i + r] = pb(r) + Rb(r, 0) * o[0] + Rb(r, 1) * o[1] + Rb(r, 2) * o[2];
    } else {
      const Eigen::Vector3d& o = markers[i].p_BM;
      for (int r = 0; r < 3; ++r)
        p_WM[3 * i + r] = pb(r) + Rb(r, 0) * o.x() + Rb(r, 1) * o.y() + Rb(r, 2) * o.z();
    }
  }
}

// World orientation of every glove sensor (num_sensors() entries in R_WS):
// R_WS = R_WB * R_BS, times exp(mount_corrections[3 s .. 3 s + 2]) when the correction
// (a rotation vector per sensor, in the sensor frame) is given.
template <typename T>
void sensor_orientations(const HandModel& m, const Mat3T<T>& R_WH, const T* angles,
                         const T* mount_corrections, Mat3T<T>* R_WS) {
  const int nb = m.num_bones();
  FT_ASSERT(nb <= kMaxKinematicBones, "hand model has ", nb, " bones, templated kinematics ",
            "support at most ", kMaxKinematicBones);
  kin_detail::StackArray<Mat3T<T>, kMaxKinematicBones> R_WB(nb);
  bone_rotations(m, R_WH, angles, R_WB.data());
  const auto& sensors = m.sensors();
  for (int s = 0; s < int(sensors.size()); ++s) {
    const Mat3T<T>& Rb = R_WB.data()[sensors[s].bone];
    R_WS[s] = kin_detail::is_identity(sensors[s].R_BS)
                  ? Rb
                  : mul_const(Rb, sensors[s].R_BS.toRotationMatrix());
    if (mount_corrections) {
      const Mat3T<T> C = rotvec_to_matrix(mount_corrections + 3 * s);
      R_WS[s] = kin_detail::mul(R_WS[s], C);
    }
  }
}

// HandModel::forward_kinematics in double, for the bones with moved[b] set (nullptr: every
// bone) and the markers and sensors riding on them, with the caller's sine and cosine
// (sin_cos(q, &s, &c)) and rest rotations as matrices (R_PB_rest[b] per bone; nullptr: each
// converted from the model's quaternion). HandModel::forward_kinematics is this with
// std::sin / std::cos; the runtime passes its faster sine and matrices converted once. The
// caller keeps moved[] closed under children (a moved parent moves its children).
template <class SinCos>
void forward_kinematics_with(const HandModel& m, const Eigen::Isometry3d& X_WH,
                             const double* angles, const bool* moved,
                             const Eigen::Matrix3d* R_PB_rest, SinCos&& sin_cos, HandData* data) {
  const auto& bones = m.bones();
  const auto& dofs = m.dofs();
  for (int b = 0; b < m.num_bones(); ++b) {
    if (moved && !moved[b]) continue;
    const BoneSpec& bone = bones[b];
    Eigen::Isometry3d& X_WB = data->X_WB[b];
    if (bone.parent < 0) {
      X_WB = X_WH;
      continue;
    }
    const Eigen::Isometry3d& X_WP = data->X_WB[bone.parent];
    X_WB.translation() = X_WP * bone.offset_P;
    // kin_detail::own_bone_rotation's steps: the rest rotation, then each angle's rotation of
    // two columns (rotate_columns).
    Eigen::Matrix3d R =
        kin_detail::is_identity(bone.R_PB_rest)
            ? Eigen::Matrix3d(X_WP.linear())
            : mul_const<double>(X_WP.linear(), R_PB_rest ? R_PB_rest[b]
                                                          : bone.R_PB_rest.toRotationMatrix());
    for (int d = 0; d < bone.num_dofs; ++d) {
      const int k = bone.first_dof + d;
      double sn, cs;
      sin_cos(angles[k], &sn, &cs);
      const int i = (dofs[k].axis + 1) % 3, j = (dofs[k].axis + 2) % 3;
      for (int r = 0; r < 3; ++r) {
        const double a = R(r, i), e = R(r, j);
        R(r, i) = cs * a + sn * e;
        R(r, j) = cs * e - sn * a;
      }
    }
    X_WB.linear() = R;
  }
  for (int i = 0; i < m.num_markers(); ++i) {
    const MarkerSpec& mk = m.markers()[i];
    if (!moved || moved[mk.bone]) data->p_WM.col(i) = data->X_WB[mk.bone] * mk.p_BM;
  }
  for (int i = 0; i < m.num_sensors(); ++i) {
    const SensorSpec& sensor = m.sensors()[i];
    if (!moved || moved[sensor.bone])
      data->R_WS[i] = Eigen::Quaterniond(data->X_WB[sensor.bone].linear()) * sensor.R_BS;
  }
}

}  // namespace fingertrack::hand
