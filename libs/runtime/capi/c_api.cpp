// The C API over fingertrack::runtime::Tracker. Every entry point catches everything: no exception
// crosses into C.
#include "fingertrack/runtime/fingertrack.h"

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <exception>
#include <limits>
#include <new>
#include <string>

#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/runtime/tracker.h"

static_assert(FT_VERSION_NUMBER > 0, "version macros");

struct ft_tracker {
  explicit ft_tracker(fingertrack::runtime::Tracker t) : tracker(std::move(t)), bones(tracker.bone_names()) {
    const fingertrack::hand::HandModel* hand = tracker.hand_model();
    const auto& joints = tracker.bundle().joint_names;
    joint_bone.assign(joints.size(), -1);
    joint_axis.assign(joints.size(), -1);
    if (hand)
      for (size_t j = 0; j < joints.size(); ++j) {
        const int d = hand->dof_index(joints[j]);
        if (d < 0) continue;
        joint_bone[j] = hand->dofs()[size_t(d)].bone;
        joint_axis[j] = hand->dofs()[size_t(d)].axis;
      }
  }
  fingertrack::runtime::Tracker tracker;
  std::vector<std::string> bones;
  std::vector<int> joint_bone, joint_axis;
  mutable std::string error;
};

namespace {

// The calling thread's last error when there is no handle. A plain array: a thread_local
// with a destructor would keep the library from unloading (dlclose) until the thread exits.
thread_local char g_thread_error[1024];

void set_thread_error(const char* message) noexcept {
  std::snprintf(g_thread_error, sizeof g_thread_error, "%s", message);
}

// Stores the message built by `make` (which may allocate, hence throw) and returns `code`.
// Building the message inside the try keeps even std::bad_alloc on this side of the C
// boundary; the message is then the plain text of the status.
template <typename Make>
ft_status fail_with(const ft_tracker* t, ft_status code, Make&& make) noexcept {
  try {
    const std::string message = make();
    if (t)
      t->error = message;
    else
      set_thread_error(message.c_str());
  } catch (...) {
    if (t)
      t->error.clear();  // never allocates
    else
      g_thread_error[0] = '\0';
  }
  return code;
}
ft_status fail(const ft_tracker* t, ft_status code, const char* message) noexcept {
  return fail_with(t, code, [&] { return std::string(message); });
}

// Runs f, turning exceptions into status codes and messages.
template <typename F>
ft_status guarded(const ft_tracker* t, F&& f) noexcept {
  try {
    f();
    if (t) t->error.clear();
    return FT_OK;
  } catch (const fingertrack::core::InputError& e) {
    return fail(t, FT_ERROR_INPUT, e.what());
  } catch (const fingertrack::core::InternalError& e) {
    return fail(t, FT_ERROR_INTERNAL, e.what());
  } catch (const std::bad_alloc&) {
    return fail(t, FT_ERROR_INTERNAL, "out of memory");
  } catch (const std::exception& e) {
    return fail(t, FT_ERROR_INTERNAL, e.what());
  } catch (...) {
    return fail(t, FT_ERROR_INTERNAL, "unknown error");
  }
}

ft_status check_size(const ft_tracker* t, const void* p, int n, int expected,
                     const char* what) noexcept {
  if (!t) return fail_with(nullptr, FT_ERROR_INVALID_ARGUMENT,
                           [&] { return std::string(what) + ": tracker is NULL"; });
  if (!p) return fail_with(t, FT_ERROR_INVALID_ARGUMENT,
                           [&] { return std::string(what) + ": output is NULL"; });
  if (n != expected)
    return fail_with(t, FT_ERROR_INVALID_ARGUMENT, [&] {
      return std::string(what) + ": " + std::to_string(n) + " given, the model has " +
             std::to_string(expected);
    });
  return FT_OK;
}

// The first layouts with struct_size (0.2): the smallest sizes ever accepted. Later versions
// append fields; a caller built against 0.2 then passes these sizes and gets these fields.
// ft_tracker_options of 0.2.0 ended at max_finger_correction_rad (use_classical_blend came after).
constexpr size_t kOptionsSizeV0_2 = offsetof(ft_tracker_options, use_classical_blend);
constexpr size_t kFrameInfoSizeV0_2 = sizeof(ft_frame_info);
constexpr size_t kConventionsSizeV0_2 = sizeof(ft_conventions);

ft_status check_struct_size(const ft_tracker* t, size_t given, size_t needed, const char* what,
                            const char* init) noexcept {
  if (given >= needed) return FT_OK;
  return fail_with(t, FT_ERROR_INVALID_ARGUMENT, [&] {
    return std::string(what) + "->struct_size is " + std::to_string(given) + ", expected at least " +
           std::to_string(needed) + " (" + init + ")";
  });
}

// Copies the fields of `full` that fit in the caller's struct (its struct_size kept).
template <typename T>
void copy_fitting(const T& full, T* out) {
  const size_t n = std::min(out->struct_size, sizeof(T));
  const size_t size = out->struct_size;
  std::memcpy(static_cast<void*>(out), &full, n);
  out->struct_size = size;
}

ft_status to_tracker_options(const ft_tracker_options* o, fingertrack::runtime::TrackerOptions* opt) {
  if (!o) return FT_OK;
  const ft_status st = check_struct_size(nullptr, o->struct_size, kOptionsSizeV0_2,
                                         "ft_tracker_create: options",
                                         "fill it with ft_tracker_options_init first");
  if (st != FT_OK) return st;
  opt->use_offsets = o->use_offsets != 0;
  opt->smooth_reentry = o->smooth_reentry != 0;
  opt->offset_decay_m_per_s = o->offset_decay_m_per_s;
  opt->offset_cap_m = o->offset_cap_m;
  opt->max_gap_s = o->max_gap_s;
  opt->postprocess_fingers = o->postprocess_fingers != 0;
  opt->hidden_offset_time_constant_s = o->hidden_offset_time_constant_s;
  opt->reject_outliers = o->reject_outliers != 0;
  opt->alignment_tolerance_m = o->alignment_tolerance_m;
  opt->reach_tolerance_m = o->reach_tolerance_m;
  opt->decay_while_occluded = o->decay_while_occluded != 0;
  opt->max_finger_correction_rad = o->max_finger_correction_rad;
  // Fields appended after 0.2.0: read only when the caller's struct holds them.
  if (o->struct_size >= offsetof(ft_tracker_options, use_classical_blend) + sizeof(int))
    opt->use_classical_blend = o->use_classical_blend != 0;
  if (o->struct_size >= offsetof(ft_tracker_options, hidden_offset_motion_scale_m) + sizeof(double))
    opt->hidden_offset_motion_scale_m = o->hidden_offset_motion_scale_m;
  if (o->struct_size >= offsetof(ft_tracker_options, alignment_reanchor_s) + sizeof(double))
    opt->alignment_reanchor_s = o->alignment_reanchor_s;
  if (o->struct_size >= offsetof(ft_tracker_options, reentry_blend_while_hidden) + sizeof(int))
    opt->reentry_blend_while_hidden = o->reentry_blend_while_hidden != 0;
  if (o->struct_size >= offsetof(ft_tracker_options, weight_precision) + sizeof(int)) {
    if (o->weight_precision != FT_WEIGHTS_FLOAT && o->weight_precision != FT_WEIGHTS_HALF)
      return fail_with(nullptr, FT_ERROR_INVALID_ARGUMENT, [&] {
        return "ft_tracker_create: options->weight_precision is " +
               std::to_string(o->weight_precision) + ", expected FT_WEIGHTS_FLOAT (0) or FT_WEIGHTS_HALF (1)";
      });
    opt->weight_precision = o->weight_precision == FT_WEIGHTS_HALF
                                ? fingertrack::runtime::WeightPrecision::kHalf
                                : fingertrack::runtime::WeightPrecision::kFloat;
  }
  return FT_OK;
}

template <typename Load>
ft_status create(const ft_tracker_options* options, ft_tracker** out, Load&& load) {
  fingertrack::runtime::TrackerOptions opt;
  ft_status st = to_tracker_options(options, &opt);
  if (st != FT_OK) return st;
  if (guarded(nullptr, [&] { opt.validate(); }) != FT_OK) return FT_ERROR_INVALID_ARGUMENT;
  st = guarded(nullptr, [&] { *out = new ft_tracker(fingertrack::runtime::Tracker(load(), opt)); });
  if (st == FT_OK) {
    g_thread_error[0] = '\0';
    return FT_OK;
  }
  // Everything that goes wrong while loading is about the model file.
  return st == FT_ERROR_INPUT ? FT_ERROR_MODEL : st;
}

// fingertrack (right-handed, up_axis up) -> engine: out[i] = sign[i] * in[perm[i]] * scale.
struct AxisMap {
  int perm[3];
  float sign[3];
  float scale;
};

bool axis_map(ft_engine engine, ft_axis up, AxisMap* m) {
  const bool z_up = up == FT_AXIS_Z;
  if (up != FT_AXIS_Z && up != FT_AXIS_Y) return false;
  if (engine == FT_ENGINE_UNITY) {
    *m = z_up ? AxisMap{{0, 2, 1}, {1, 1, 1}, 1.0f} : AxisMap{{0, 1, 2}, {1, 1, -1}, 1.0f};
    return true;
  }
  if (engine == FT_ENGINE_UNREAL) {
    *m = z_up ? AxisMap{{0, 1, 2}, {1, -1, 1}, 100.0f} : AxisMap{{0, 2, 1}, {1, 1, 1}, 100.0f};
    return true;
  }
  return false;
}

ft_status convert(ft_engine engine, ft_axis up, const float* in, float* out, bool rotation,
                  bool to_engine, const char* what) {
  AxisMap m;
  if (!in || !out)
    return fail_with(nullptr, FT_ERROR_INVALID_ARGUMENT, [&] { return std::string(what) + ": array is NULL"; });
  if (!axis_map(engine, up, &m))
    return fail_with(nullptr, FT_ERROR_INVALID_ARGUMENT, [&] {
      return std::string(what) + ": engine " + std::to_string(int(engine)) + " / up axis " +
             std::to_string(int(up)) + " unknown (FT_ENGINE_UNITY or FT_ENGINE_UNREAL; FT_AXIS_Y or FT_AXIS_Z)";
    });
  const float* v = rotation ? in + 1 : in;
  float r[3];
  for (int i = 0; i < 3; ++i) {
    // Rotations: (w, v) -> (w, -M v); back: the transpose of M (a signed permutation).
    const float s = rotation ? -m.sign[i] : to_engine ? m.sign[i] * m.scale : m.sign[i] / m.scale;
    if (to_engine)
      r[i] = s * v[m.perm[i]];
    else
      r[m.perm[i]] = s * v[i];
  }
  if (rotation) out[0] = in[0];
  std::copy(r, r + 3, rotation ? out + 1 : out);
  return FT_OK;
}

}  // namespace

extern "C" {

const char* ft_version(void) { return FT_VERSION; }
int ft_version_number(void) { return FT_VERSION_NUMBER; }

const char* ft_status_string(ft_status s) {
  switch (s) {
    case FT_OK: return "ok";
    case FT_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case FT_ERROR_MODEL: return "model error";
    case FT_ERROR_INPUT: return "input error";
    case FT_ERROR_INTERNAL: return "internal error";
    case FT_NO_ANGLES: return "no angles (marker-only model)";
  }
  return "unknown status";
}

void ft_tracker_options_init(ft_tracker_options* o) {
  if (!o) return;
  const fingertrack::runtime::TrackerOptions d;
  std::memset(static_cast<void*>(o), 0, sizeof *o);
  o->struct_size = sizeof *o;
  o->use_offsets = d.use_offsets;
  o->smooth_reentry = d.smooth_reentry;
  o->offset_decay_m_per_s = d.offset_decay_m_per_s;
  o->offset_cap_m = d.offset_cap_m;
  o->max_gap_s = d.max_gap_s;
  o->postprocess_fingers = d.postprocess_fingers;
  o->hidden_offset_time_constant_s = d.hidden_offset_time_constant_s;
  o->reject_outliers = d.reject_outliers;
  o->alignment_tolerance_m = d.alignment_tolerance_m;
  o->reach_tolerance_m = d.reach_tolerance_m;
  o->decay_while_occluded = d.decay_while_occluded;
  o->max_finger_correction_rad = d.max_finger_correction_rad;
  o->use_classical_blend = d.use_classical_blend;
  o->hidden_offset_motion_scale_m = d.hidden_offset_motion_scale_m;
  o->alignment_reanchor_s = d.alignment_reanchor_s;
  o->reentry_blend_while_hidden = d.reentry_blend_while_hidden;
  o->weight_precision =
      d.weight_precision == fingertrack::runtime::WeightPrecision::kHalf ? FT_WEIGHTS_HALF : FT_WEIGHTS_FLOAT;
}

void ft_frame_info_init(ft_frame_info* info) {
  if (!info) return;
  std::memset(static_cast<void*>(info), 0, sizeof *info);
  info->struct_size = sizeof *info;
}

ft_status ft_tracker_create(const char* model_path, const ft_tracker_options* options,
                            ft_tracker** out) {
  if (!out) return fail(nullptr, FT_ERROR_INVALID_ARGUMENT, "ft_tracker_create: out is NULL");
  *out = nullptr;
  if (!model_path)
    return fail(nullptr, FT_ERROR_INVALID_ARGUMENT, "ft_tracker_create: model_path is NULL");
  return create(options, out, [&] { return fingertrack::runtime::load_model_file(model_path); });
}

ft_status ft_tracker_create_from_memory(const void* data, size_t size,
                                        const ft_tracker_options* options, ft_tracker** out) {
  if (!out)
    return fail(nullptr, FT_ERROR_INVALID_ARGUMENT, "ft_tracker_create_from_memory: out is NULL");
  *out = nullptr;
  if (!data && size > 0)
    return fail(nullptr, FT_ERROR_INVALID_ARGUMENT, "ft_tracker_create_from_memory: data is NULL");
  return create(options, out, [&] {
    return fingertrack::runtime::load_model_bytes(data, size,
                                         "model in memory (" + std::to_string(size) + " bytes)");
  });
}

void ft_tracker_destroy(ft_tracker* t) { delete t; }

const char* ft_last_error_message(const ft_tracker* t) {
  return t ? t->error.c_str() : g_thread_error;
}

int ft_tracker_num_markers(const ft_tracker* t) { return t ? t->tracker.num_markers() : 0; }
int ft_tracker_num_joints(const ft_tracker* t) { return t ? t->tracker.num_joints() : 0; }
int ft_tracker_num_bones(const ft_tracker* t) { return t ? int(t->bones.size()) : 0; }

const char* ft_tracker_marker_name(const ft_tracker* t, int i) {
  if (!t || i < 0 || i >= t->tracker.num_markers()) return nullptr;
  return t->tracker.bundle().marker_names[i].c_str();
}
const char* ft_tracker_joint_name(const ft_tracker* t, int i) {
  if (!t || i < 0 || i >= t->tracker.num_joints()) return nullptr;
  return t->tracker.bundle().joint_names[i].c_str();
}
const char* ft_tracker_bone_name(const ft_tracker* t, int i) {
  if (!t || i < 0 || i >= int(t->bones.size())) return nullptr;
  return t->bones[i].c_str();
}

int ft_tracker_is_alignment_marker(const ft_tracker* t, int i) {
  if (!t || i < 0 || i >= t->tracker.num_markers()) return -1;
  const auto& a = t->tracker.bundle().alignment_markers;
  return std::find(a.begin(), a.end(), i) != a.end() ? 1 : 0;
}

ft_hand_side ft_tracker_hand_side(const ft_tracker* t) {
  return t && t->tracker.bundle().hand == "right" ? FT_HAND_RIGHT : FT_HAND_LEFT;
}

int ft_tracker_bone_parent(const ft_tracker* t, int bone) {
  if (!t || bone < 0 || bone >= int(t->bones.size())) return -2;
  return t->tracker.hand_model()->bones()[size_t(bone)].parent;
}

ft_status ft_tracker_get_skeleton(const ft_tracker* t, int* parents, float* rest_offsets,
                                  float* rest_rotations_wxyz, int n) {
  if (!t) return fail(nullptr, FT_ERROR_INVALID_ARGUMENT, "ft_tracker_get_skeleton: tracker is NULL");
  if (n != int(t->bones.size()))
    return fail_with(t, FT_ERROR_INVALID_ARGUMENT, [&] {
      return "ft_tracker_get_skeleton: " + std::to_string(n) + " bones given, the model has " +
             std::to_string(t->bones.size());
    });
  const fingertrack::hand::HandModel* hand = t->tracker.hand_model();
  for (int b = 0; b < n; ++b) {
    const fingertrack::hand::BoneSpec& bs = hand->bones()[size_t(b)];
    if (parents) parents[b] = bs.parent;
    if (rest_offsets)
      for (int k = 0; k < 3; ++k) rest_offsets[3 * b + k] = float(bs.offset_P[k]);
    if (rest_rotations_wxyz) fingertrack::core::quat_to_wxyz(bs.R_PB_rest, rest_rotations_wxyz + 4 * b);
  }
  return FT_OK;
}

int ft_tracker_joint_bone(const ft_tracker* t, int j) {
  return t && j >= 0 && j < int(t->joint_bone.size()) ? t->joint_bone[size_t(j)] : -1;
}
int ft_tracker_joint_axis(const ft_tracker* t, int j) {
  return t && j >= 0 && j < int(t->joint_axis.size()) ? t->joint_axis[size_t(j)] : -1;
}

ft_status ft_tracker_get_conventions(const ft_tracker* t, ft_conventions* out) {
  const ft_status st = check_size(t, out, 1, 1, "ft_tracker_get_conventions");
  if (st != FT_OK) return st;
  if (check_struct_size(t, out->struct_size, kConventionsSizeV0_2, "ft_tracker_get_conventions: out",
                        "set it to sizeof(ft_conventions)") != FT_OK)
    return FT_ERROR_INVALID_ARGUMENT;
  ft_conventions c;
  std::memset(static_cast<void*>(&c), 0, sizeof c);
  c.right_handed = 1;
  c.up_axis = FT_AXIS_Z;
  c.metres_per_unit = 1.0;
  c.radians_per_unit = 1.0;
  c.seconds_per_unit = 1.0;
  c.quaternion_wxyz = 1;
  c.hand_side = ft_tracker_hand_side(t);
  if (const fingertrack::hand::HandModel* hand = t->tracker.hand_model()) {
    for (int k = 0; k < 3; ++k) {
      c.finger_axis_H[k] = float(hand->length_axis_H()[k]);
      c.across_palm_axis_H[k] = float(hand->width_axis_H()[k]);
    }
  }
  copy_fitting(c, out);
  t->error.clear();
  return FT_OK;
}

ft_status ft_tracker_update(ft_tracker* t, double timestamp_s, const float* positions,
                            const uint8_t* visible, int n_markers) {
  if (!t) return fail(nullptr, FT_ERROR_INVALID_ARGUMENT, "ft_tracker_update: tracker is NULL");
  if (!positions || !visible)
    return fail(t, FT_ERROR_INVALID_ARGUMENT, "ft_tracker_update: positions or visible is NULL");
  return guarded(t, [&] { t->tracker.update(timestamp_s, positions, visible, n_markers); });
}

ft_status ft_tracker_reset(ft_tracker* t) {
  if (!t) return fail(nullptr, FT_ERROR_INVALID_ARGUMENT, "ft_tracker_reset: tracker is NULL");
  return guarded(t, [&] { t->tracker.reset(); });
}

ft_track_state ft_tracker_state(const ft_tracker* t) {
  if (!t) return FT_STATE_NO_POSE;
  switch (t->tracker.last().status) {
    case fingertrack::runtime::TrackStatus::kTracked: return FT_STATE_TRACKED;
    case fingertrack::runtime::TrackStatus::kHeld: return FT_STATE_HELD;
    default: return FT_STATE_NO_POSE;
  }
}

ft_status ft_tracker_get_wrist_pose(const ft_tracker* t, float pose7[7]) {
  const ft_status st = check_size(t, pose7, 7, 7, "ft_tracker_get_wrist_pose");
  if (st != FT_OK) return st;
  fingertrack::core::pose_to_array7(t->tracker.last().X_WH, pose7);
  return FT_OK;
}

int ft_tracker_has_angles(const ft_tracker* t) {
  return t && t->tracker.bundle().has_joints() ? 1 : 0;
}

ft_status ft_tracker_get_angles(const ft_tracker* t, float* angles, int n) {
  if (t && !t->tracker.bundle().has_joints())
    return fail(t, FT_NO_ANGLES, "ft_tracker_get_angles: the model is marker-only (no joint angles)");
  const ft_status st = check_size(t, angles, n, t ? t->tracker.num_joints() : 0,
                                  "ft_tracker_get_angles: joint count");
  if (st != FT_OK) return st;
  const auto& a = t->tracker.last().angles;
  for (int j = 0; j < n; ++j) angles[j] = a[j];
  return FT_OK;
}

ft_status ft_tracker_get_bone_rotations(const ft_tracker* t, float* wxyz, int n) {
  if (t && !t->tracker.bundle().has_joints())
    return fail(t, FT_NO_ANGLES,
                "ft_tracker_get_bone_rotations: the model is marker-only (no joint angles)");
  const ft_status st = check_size(t, wxyz, n, t ? int(t->bones.size()) : 0,
                                  "ft_tracker_get_bone_rotations: bone count");
  if (st != FT_OK) return st;
  const auto& R = t->tracker.last().R_PB;
  for (int b = 0; b < n; ++b) fingertrack::core::quat_to_wxyz(R[b], wxyz + 4 * b);
  return FT_OK;
}

ft_status ft_tracker_get_markers(const ft_tracker* t, float* positions, uint8_t* predicted,
                                 int n) {
  if (!t) return fail(nullptr, FT_ERROR_INVALID_ARGUMENT, "ft_tracker_get_markers: tracker is NULL");
  if (n != t->tracker.num_markers())
    return fail_with(t, FT_ERROR_INVALID_ARGUMENT, [&] {
      return "ft_tracker_get_markers: " + std::to_string(n) + " markers given, the model has " +
             std::to_string(t->tracker.num_markers());
    });
  const fingertrack::runtime::TrackerFrame& f = t->tracker.last();
  if (positions)
    for (int i = 0; i < 3 * n; ++i) positions[i] = f.p_W[i];
  if (predicted)
    for (int i = 0; i < n; ++i) predicted[i] = f.predicted[i];
  return FT_OK;
}

ft_status ft_tracker_get_frame_info(const ft_tracker* t, ft_frame_info* info) {
  const ft_status st = check_size(t, info, 1, 1, "ft_tracker_get_frame_info");
  if (st != FT_OK) return st;
  if (check_struct_size(t, info->struct_size, kFrameInfoSizeV0_2, "ft_tracker_get_frame_info: info",
                        "fill it with ft_frame_info_init first") != FT_OK)
    return FT_ERROR_INVALID_ARGUMENT;
  const fingertrack::runtime::TrackerFrame& f = t->tracker.last();
  ft_frame_info full;
  std::memset(static_cast<void*>(&full), 0, sizeof full);
  full.num_visible = f.num_visible;
  full.num_outliers = f.num_outliers;
  full.alignment_rejected = f.alignment_rejected ? 1 : 0;
  full.num_angles_clamped = f.num_angles_clamped;
  full.num_filled_limited = f.num_filled_limited;
  full.state = ft_tracker_state(t);
  full.timestamp_s = f.timestamp_s;
  full.frame_index = f.frame_index;
  full.alignment_rms_m = f.alignment_rms_m;
  full.num_predicted = f.num_predicted;
  full.num_alignment_visible = f.num_alignment_visible;
  full.pose_from_filled_alignment =
      f.status == fingertrack::runtime::TrackStatus::kTracked && f.num_alignment_visible < 3 ? 1 : 0;
  copy_fitting(full, info);
  t->error.clear();
  return FT_OK;
}

ft_status ft_tracker_get_joint_limits(const ft_tracker* t, float* lower, float* upper, int n) {
  const int J = t ? t->tracker.num_joints() : 0;
  ft_status st = check_size(t, lower, n, J, "ft_tracker_get_joint_limits: joint count");
  if (st == FT_OK) st = check_size(t, upper, n, J, "ft_tracker_get_joint_limits: joint count");
  if (st != FT_OK) return st;
  const std::vector<float>& lo = t->tracker.joint_lower();
  const std::vector<float>& hi = t->tracker.joint_upper();
  const float inf = std::numeric_limits<float>::infinity();
  for (int j = 0; j < n; ++j) {
    lower[j] = lo.empty() ? -inf : lo[j];
    upper[j] = hi.empty() ? inf : hi[j];
  }
  return FT_OK;
}

ft_status ft_position_to_engine(ft_engine e, ft_axis up, const float in[3], float out[3]) {
  return convert(e, up, in, out, false, true, "ft_position_to_engine");
}
ft_status ft_position_from_engine(ft_engine e, ft_axis up, const float in[3], float out[3]) {
  return convert(e, up, in, out, false, false, "ft_position_from_engine");
}
ft_status ft_rotation_to_engine(ft_engine e, ft_axis up, const float in[4], float out[4]) {
  return convert(e, up, in, out, true, true, "ft_rotation_to_engine");
}
ft_status ft_rotation_from_engine(ft_engine e, ft_axis up, const float in[4], float out[4]) {
  return convert(e, up, in, out, true, false, "ft_rotation_from_engine");
}
ft_status ft_pose_to_engine(ft_engine e, ft_axis up, const float in[7], float out[7]) {
  if (!in || !out)
    return fail(nullptr, FT_ERROR_INVALID_ARGUMENT, "ft_pose_to_engine: array is NULL");
  float p[7];
  ft_status st = convert(e, up, in, p, false, true, "ft_pose_to_engine");
  if (st == FT_OK) st = convert(e, up, in + 3, p + 3, true, true, "ft_pose_to_engine");
  if (st == FT_OK) std::copy(p, p + 7, out);
  return st;
}

}  // extern "C"
