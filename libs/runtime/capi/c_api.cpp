// The C API over fingertrack::Tracker. Every entry point catches everything: no exception
// crosses into C.
#include "fingertrack/runtime/fingertrack.h"

#include <exception>
#include <limits>
#include <new>
#include <string>

#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/runtime/tracker.h"

struct ft_tracker {
  explicit ft_tracker(fingertrack::Tracker t) : tracker(std::move(t)), bones(tracker.bone_names()) {}
  fingertrack::Tracker tracker;
  std::vector<std::string> bones;
  mutable std::string error;
};

namespace {

thread_local std::string g_thread_error;

// Stores the message built by `make` (which may allocate, hence throw) and returns `code`.
// Building the message inside the try keeps even std::bad_alloc on this side of the C
// boundary; the message is then the plain text of the status.
template <typename Make>
ft_status fail_with(const ft_tracker* t, ft_status code, Make&& make) noexcept {
  std::string& slot = t ? t->error : g_thread_error;
  try {
    slot = make();
  } catch (...) {
    slot.clear();  // never allocates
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
  } catch (const fingertrack::InputError& e) {
    return fail(t, FT_ERROR_INPUT, e.what());
  } catch (const fingertrack::InternalError& e) {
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

}  // namespace

extern "C" {

const char* ft_version(void) { return FT_VERSION; }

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
  const fingertrack::TrackerOptions d;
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
}

ft_status ft_tracker_create(const char* model_path, const ft_tracker_options* options,
                            ft_tracker** out) {
  if (!out) return fail(nullptr, FT_ERROR_INVALID_ARGUMENT, "ft_tracker_create: out is NULL");
  *out = nullptr;
  if (!model_path)
    return fail(nullptr, FT_ERROR_INVALID_ARGUMENT, "ft_tracker_create: model_path is NULL");
  fingertrack::TrackerOptions opt;
  if (options) {
    opt.use_offsets = options->use_offsets != 0;
    opt.smooth_reentry = options->smooth_reentry != 0;
    opt.offset_decay_m_per_s = options->offset_decay_m_per_s;
    opt.offset_cap_m = options->offset_cap_m;
    opt.max_gap_s = options->max_gap_s;
    opt.postprocess_fingers = options->postprocess_fingers != 0;
    opt.hidden_offset_time_constant_s = options->hidden_offset_time_constant_s;
    opt.reject_outliers = options->reject_outliers != 0;
    opt.alignment_tolerance_m = options->alignment_tolerance_m;
    opt.reach_tolerance_m = options->reach_tolerance_m;
  }
  if (guarded(nullptr, [&] { opt.validate(); }) != FT_OK) return FT_ERROR_INVALID_ARGUMENT;
  const ft_status st = guarded(nullptr, [&] {
    *out = new ft_tracker(fingertrack::Tracker(std::string(model_path), opt));
  });
  if (st == FT_OK) {
    g_thread_error.clear();
    return FT_OK;
  }
  // Everything that goes wrong while loading is about the model file.
  return st == FT_ERROR_INPUT ? FT_ERROR_MODEL : st;
}

void ft_tracker_destroy(ft_tracker* t) { delete t; }

const char* ft_last_error_message(const ft_tracker* t) {
  return t ? t->error.c_str() : g_thread_error.c_str();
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
    case fingertrack::TrackStatus::kTracked: return FT_STATE_TRACKED;
    case fingertrack::TrackStatus::kHeld: return FT_STATE_HELD;
    default: return FT_STATE_NO_POSE;
  }
}

ft_status ft_tracker_get_wrist_pose(const ft_tracker* t, float pose7[7]) {
  const ft_status st = check_size(t, pose7, 7, 7, "ft_tracker_get_wrist_pose");
  if (st != FT_OK) return st;
  fingertrack::pose_to_array7(t->tracker.last().X_WH, pose7);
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
  for (int b = 0; b < n; ++b) fingertrack::quat_to_wxyz(R[b], wxyz + 4 * b);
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
  const fingertrack::TrackerFrame& f = t->tracker.last();
  if (positions)
    for (int i = 0; i < 3 * n; ++i) positions[i] = f.p_W[i];
  if (predicted)
    for (int i = 0; i < n; ++i) predicted[i] = f.predicted[i];
  return FT_OK;
}

ft_status ft_tracker_get_frame_info(const ft_tracker* t, ft_frame_info* info) {
  const ft_status st = check_size(t, info, 1, 1, "ft_tracker_get_frame_info");
  if (st != FT_OK) return st;
  const fingertrack::TrackerFrame& f = t->tracker.last();
  info->num_visible = f.num_visible;
  info->num_outliers = f.num_outliers;
  info->alignment_rejected = f.alignment_rejected ? 1 : 0;
  info->num_angles_clamped = f.num_angles_clamped;
  info->num_filled_limited = f.num_filled_limited;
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

}  // extern "C"
