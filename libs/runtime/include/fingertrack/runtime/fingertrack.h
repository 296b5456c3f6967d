/* fingertrack C API: the real-time finger tracker behind an opaque handle.
 *
 * Link with libfingertrack.so. Every function returns an ft_status (FT_OK = 0) or a plain
 * value; no C++ exception crosses this boundary. After a failure, ft_last_error_message()
 * says what went wrong (for the handle, or for the calling thread when there is no handle
 * yet, e.g. a failed ft_tracker_create).
 *
 * Units: metres, radians, seconds. Quaternions (w, x, y, z). Poses as 7 floats: position
 * (x, y, z) then quaternion (w, x, y, z). Marker arrays are x, y, z per marker in the
 * model's marker order (ft_tracker_marker_name). A missing marker is visible = 0 (its
 * coordinates are then ignored; NaN is fine). One handle is used by one thread at a time.
 *
 * Robustness: any frame gives finite results. A visible marker with a non-finite coordinate
 * or one beyond 10 km counts as missing. With reject_outliers (the default), a visible marker
 * that cannot belong to the hand counts as missing for that frame: an alignment marker
 * (rigid, back of the hand) whose distances to the others differ from the template's by more
 * than alignment_tolerance_m, or
 * another marker farther from its finger's first joint than the hand model's bone lengths
 * allow plus reach_tolerance_m. When the visible alignment markers do not fit and the wrong
 * one cannot be told (3 visible, or no single one explains the misfit), the whole frame is
 * rejected: the last pose and the last filled marker positions are held.
 * When the model file has a hand model (exports from `fingertrack export` have one), every
 * angle is within its joint limits (ft_tracker_get_joint_limits): the joint predictor's
 * angles are clamped to them and the finger post-processing stays inside them; filled
 * (predicted) markers are kept within the same reach as observed ones. The counts of what
 * was rejected or clamped in the last frame: ft_tracker_get_frame_info.
 */
#ifndef FINGERTRACK_RUNTIME_FINGERTRACK_H
#define FINGERTRACK_RUNTIME_FINGERTRACK_H

#include <stddef.h>
#include <stdint.h>

#if defined(FT_BUILDING_C_API)
#define FT_API __attribute__((visibility("default")))
#else
#define FT_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ft_tracker ft_tracker; /* opaque */

typedef enum ft_status {
  FT_OK = 0,
  FT_ERROR_INVALID_ARGUMENT = 1, /* NULL pointer, wrong array size, index out of range */
  FT_ERROR_MODEL = 2,            /* model file missing, unreadable or not a fingertrack export */
  FT_ERROR_INPUT = 3,            /* bad frame: wrong marker count, timestamp going backwards */
  FT_ERROR_INTERNAL = 4,         /* a bug in fingertrack (please report the message) */
  FT_NO_ANGLES = 5               /* marker-only model: no joint angles or bone rotations */
} ft_status;

typedef enum ft_track_state {
  FT_STATE_TRACKED = 0, /* pose from this frame */
  FT_STATE_HELD = 1,    /* too few markers visible: last pose repeated */
  FT_STATE_NO_POSE = 2  /* nothing tracked yet: identity pose, zero angles */
} ft_track_state;

typedef struct ft_tracker_options {
  int use_offsets;                  /* 1: temporal offsets (default 1) */
  int smooth_reentry;               /* 1: reappearing markers blend back (default 1) */
  double offset_decay_m_per_s;      /* default 0.25 */
  double offset_cap_m;              /* default 0.1 */
  double max_gap_s;                 /* restart temporal logic after a gap (default 1.0; 0 off) */
  int postprocess_fingers;          /* 1: point fingers at observed tips (default 1) */
  double hidden_offset_time_constant_s; /* offset of a still-hidden marker fades (default 0.5; 0 holds) */
  int reject_outliers;              /* 1: markers inconsistent with the hand count as missing (default 1) */
  double alignment_tolerance_m;     /* distance change between alignment markers allowed (default 0.02) */
  double reach_tolerance_m;         /* distance beyond a marker's reach allowed (default 0.02) */
} ft_tracker_options;

/* What the last update did with its input (see Robustness above). */
typedef struct ft_frame_info {
  int num_visible;         /* markers used as observed, after the outlier test */
  int num_outliers;        /* visible markers rejected as inconsistent with the hand */
  int alignment_rejected;  /* 1: the alignment markers fit no template: the pose is held */
  int num_angles_clamped;  /* predicted angles that were outside the joint limits */
  int num_filled_limited;  /* filled markers pulled back within reach of the hand */
} ft_frame_info;

FT_API const char* ft_version(void);
FT_API const char* ft_status_string(ft_status status);

/* Fills the defaults. */
FT_API void ft_tracker_options_init(ft_tracker_options* options);

/* Loads a model file (.pt from `fingertrack export`). options may be NULL (defaults). On
 * failure *out is NULL and ft_last_error_message(NULL) explains. */
FT_API ft_status ft_tracker_create(const char* model_path, const ft_tracker_options* options,
                                   ft_tracker** out);
FT_API void ft_tracker_destroy(ft_tracker* tracker);

/* The last error of this handle, or of the calling thread when tracker is NULL; "" if none.
 * The string stays valid until the next call on the same handle / thread. */
FT_API const char* ft_last_error_message(const ft_tracker* tracker);

FT_API int ft_tracker_num_markers(const ft_tracker* tracker);
FT_API int ft_tracker_num_joints(const ft_tracker* tracker);
FT_API int ft_tracker_num_bones(const ft_tracker* tracker); /* 0 without hand model */
/* Names; NULL when the index is out of range. */
FT_API const char* ft_tracker_marker_name(const ft_tracker* tracker, int index);
FT_API const char* ft_tracker_joint_name(const ft_tracker* tracker, int index);
FT_API const char* ft_tracker_bone_name(const ft_tracker* tracker, int index);

/* One frame: positions 3 * n_markers floats (world, metres), visible n_markers bytes
 * (1 = observed). Timestamps in seconds, never decreasing. */
FT_API ft_status ft_tracker_update(ft_tracker* tracker, double timestamp_s,
                                   const float* positions, const uint8_t* visible,
                                   int n_markers);
FT_API ft_status ft_tracker_reset(ft_tracker* tracker);

/* Results of the last update. */
FT_API ft_track_state ft_tracker_state(const ft_tracker* tracker);
/* Wrist pose X_WH: 7 floats. */
FT_API ft_status ft_tracker_get_wrist_pose(const ft_tracker* tracker, float pose7[7]);
/* 1 when the model predicts joint angles; 0 for a marker-only model (trained with
 * `fingertrack train --model marker`): it fills the markers and gives the wrist pose, has 0
 * joints and 0 bones, and ft_tracker_get_angles / ft_tracker_get_bone_rotations return
 * FT_NO_ANGLES (no output written). */
FT_API int ft_tracker_has_angles(const ft_tracker* tracker);
/* n_joints angles, radians, joint order. FT_NO_ANGLES for a marker-only model. */
FT_API ft_status ft_tracker_get_angles(const ft_tracker* tracker, float* angles, int n_joints);
/* n_bones local rotations R_PB (w, x, y, z), bone order. FT_NO_ANGLES for a marker-only
 * model. */
FT_API ft_status ft_tracker_get_bone_rotations(const ft_tracker* tracker, float* wxyz,
                                               int n_bones);
/* Filled marker positions (3 * n_markers) and 1 = predicted flags (n_markers); either
 * pointer may be NULL. */
FT_API ft_status ft_tracker_get_markers(const ft_tracker* tracker, float* positions,
                                        uint8_t* predicted, int n_markers);
FT_API ft_status ft_tracker_get_frame_info(const ft_tracker* tracker, ft_frame_info* info);
/* Joint limits (radians, joint order, n_joints each) that every reported angle is within;
 * -INFINITY / +INFINITY when the model file has no hand model (angles not limited). */
FT_API ft_status ft_tracker_get_joint_limits(const ft_tracker* tracker, float* lower,
                                             float* upper, int n_joints);

#ifdef __cplusplus
}
#endif

#endif /* FINGERTRACK_RUNTIME_FINGERTRACK_H */
