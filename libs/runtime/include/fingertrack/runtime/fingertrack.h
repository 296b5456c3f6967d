/* fingertrack C API: the real-time finger tracker behind an opaque handle. This C API is the
 * interface of the embeddable runtime (libfingertrack.so, or libfingertrack.a + -lstdc++ -lm);
 * the library's C++ symbols are hidden. It needs the C/C++ runtime only (no libtorch).
 *
 * Every function returns an ft_status (FT_OK = 0) or a plain value; no C++ exception crosses
 * this boundary, and update() never allocates. After a failure, ft_last_error_message()
 * says what went wrong (for the handle, or for the calling thread when there is no handle
 * yet, e.g. a failed ft_tracker_create).
 *
 * Conventions (ft_tracker_get_conventions): metres, radians, seconds; every frame is
 * right-handed; quaternions (w, x, y, z); poses as 7 floats: position (x, y, z) then
 * quaternion (w, x, y, z). The world frame W is the frame of the marker positions you pass:
 * the tracker uses no up direction and returns the wrist pose and the filled markers in that
 * same frame (fingertrack's own files, e.g. `fingertrack simulate`, are +Z up). The input
 * must be right-handed: convert left-handed engine coordinates with ft_position_from_engine
 * first (a mirrored hand does not fit the template). Marker arrays are x, y, z per marker in
 * the model's marker order (ft_tracker_marker_name). A missing marker is visible = 0 (its
 * coordinates are then ignored; NaN is fine).
 *
 * Driving a skinned hand: the skeleton is queryable (ft_tracker_get_skeleton: bone names,
 * parents, rest offsets and rest rotations, ft_tracker_hand_side). Each frame, the root bone
 * (the wrist, bone 0) takes the wrist pose, and every other bone B the local transform
 * (translation = its rest offset in the parent frame, rotation = R_PB from
 * ft_tracker_get_bone_rotations, which includes the rest rotation): X_WB = X_WP * [R_PB | offset].
 * Unity and Unreal are left-handed (Unity +Y up, metres; Unreal +Z up, centimetres):
 * ft_pose_to_engine / ft_position_to_engine / ft_rotation_to_engine convert positions, rest
 * offsets, the wrist pose and the local bone rotations alike (a mirror M of one axis after the
 * up axis is mapped: p' = s M p, q' = (w, -M v) for q = (w, v)). Use the bone rotations, not
 * the angles, in an engine: an angle about an axis changes sign under the mirror. Unity's
 * Quaternion(x, y, z, w) takes the converted out[1], out[2], out[3], out[0].
 *
 * Lifetimes: the strings of a handle (names) stay valid until ft_tracker_destroy; the error
 * message until the next call on the same handle (or, for NULL, on the same thread);
 * ft_version() and ft_status_string() return static strings. Arrays you pass are only read
 * during the call (ft_tracker_create_from_memory copies what it needs: free the buffer after).
 *
 * Threads: ft_tracker_create, ft_tracker_create_from_memory and ft_tracker_destroy may run on
 * any threads at the same time (for different handles); the library has no global state but
 * the per-thread error message. The calls on one handle (update, reset, every getter) must
 * not overlap: use a handle from one thread at a time. Different handles run in parallel.
 *
 * ABI: structs that may grow start with struct_size (set by their _init function, or to
 * sizeof the struct); the library reads and writes only the fields that fit. FT_VERSION_* is
 * the header's version, ft_version_number() the library's. While the major version is 0 a
 * minor version may change the ABI (the soname is libfingertrack.so.0.MINOR).
 *
 * Robustness: any frame gives finite results. A visible marker with a non-finite coordinate
 * or one beyond 10 km counts as missing. With reject_outliers (the default), a visible marker
 * that cannot belong to the hand counts as missing for that frame: an alignment marker
 * (rigid, back of the hand) whose distances to the others differ from the template's by more
 * than alignment_tolerance_m, or
 * another marker farther from its finger's first joint than the hand model's bone lengths
 * allow plus reach_tolerance_m. When the visible alignment markers do not fit and the wrong
 * one cannot be told (3 visible, or no single one explains the misfit), the whole frame is
 * rejected: the last pose and the last filled marker positions are held. A hand whose
 * alignment markers keep their own distances, other than the template's (another hand size),
 * for alignment_reanchor_s is then tested against those (until ft_tracker_reset).
 * When the model file has a hand model (exports from `fingertrack export` have one), every
 * angle is within its joint limits (ft_tracker_get_joint_limits): the joint predictor's
 * angles are clamped to them and the finger post-processing stays inside them; filled
 * (predicted) markers are kept within the same reach as observed ones. The counts of what
 * was rejected or clamped in the last frame: ft_tracker_get_frame_info.
 *
 * Back-of-hand markers hidden: a frame is tracked when the visible markers (any of them, 3 or
 * more not on a line) can be aligned to the template, not only when the alignment markers are
 * seen (models that align on every visible marker: the reference's and fingertrack's default;
 * a model aligned on the alignment markers only holds the pose instead). With all alignment
 * markers hidden the marker predictor fills them from the other
 * markers and the wrist pose rests on those filled positions: less accurate than an observed
 * back of the hand. ft_frame_info says so: num_alignment_visible < 3 and
 * pose_from_filled_alignment = 1.
 */
#ifndef FINGERTRACK_RUNTIME_FINGERTRACK_H
#define FINGERTRACK_RUNTIME_FINGERTRACK_H

#include <stddef.h>
#include <stdint.h>

#define FT_VERSION_MAJOR 0
#define FT_VERSION_MINOR 2
#define FT_VERSION_PATCH 2
/* MAJOR * 10000 + MINOR * 100 + PATCH, comparable with ft_version_number(). */
#define FT_VERSION_NUMBER (FT_VERSION_MAJOR * 10000 + FT_VERSION_MINOR * 100 + FT_VERSION_PATCH)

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

/* Tracker options: ft_tracker_options_init fills the defaults (and struct_size). */
typedef struct ft_tracker_options {
  size_t struct_size;               /* sizeof(ft_tracker_options) (set by ft_tracker_options_init) */
  int use_offsets;                  /* 1: temporal offsets (default 1) */
  int smooth_reentry;               /* 1: reappearing markers blend back (default 1) */
  double offset_decay_m_per_s;      /* default 0.25 */
  double offset_cap_m;              /* default 0.1 */
  double max_gap_s;                 /* restart temporal logic after a gap (default 1.0; 0 off) */
  int postprocess_fingers;          /* 1: point fingers at observed tips (default 1) */
  double hidden_offset_time_constant_s; /* offset of a still-hidden marker fades (default 1; 0 holds) */
  int reject_outliers;              /* 1: markers inconsistent with the hand count as missing (default 1) */
  double alignment_tolerance_m;     /* distance change between alignment markers allowed (default 0.02) */
  double reach_tolerance_m;         /* distance beyond a marker's reach allowed (default 0.02) */
  int decay_while_occluded;         /* 1: a hidden marker's offset also shrinks at offset_decay_m_per_s (default 0) */
  double max_finger_correction_rad; /* largest post-processing rotation of a finger (default 2 deg; pi: never clamps) */
  int use_classical_blend;          /* 1: filled markers blended with the affine combination as the
                                       model's classical_blend says (default 1; since 0.2.1) */
  double hidden_offset_motion_scale_m; /* offset of a still-hidden marker also fades by
                                       exp(-d / this) as the net's prediction moves d away
                                       from the one it was based on (default 0.1; 0 off; since 0.2.1) */
  int weight_precision;             /* FT_WEIGHTS_FLOAT or FT_WEIGHTS_HALF: the marker net's
                                       weights in IEEE half (the joint net's stay float), float
                                       accumulation (faster; the outputs move a little; float
                                       without F16C). Default
                                       FT_WEIGHTS_FLOAT (since 0.2.1) */
  double alignment_reanchor_s;      /* after the alignment markers have failed the distance test
                                       this long while keeping their own distances, those become
                                       the reference (another hand size; default 0.25; 0: always
                                       the template's; since 0.2.2) */
  int reentry_blend_while_hidden;   /* 1: a marker hidden again keeps the smoothing of its last
                                       reappearance (smoother, larger errors under flicker);
                                       default 0: it reports its estimate (since 0.2.2) */
} ft_tracker_options;

/* ft_tracker_options.weight_precision */
#define FT_WEIGHTS_FLOAT 0
#define FT_WEIGHTS_HALF 1

/* What the last update did with its input (see Robustness and Back-of-hand markers above).
 * Set struct_size (ft_frame_info_init) before ft_tracker_get_frame_info. */
typedef struct ft_frame_info {
  size_t struct_size;      /* sizeof(ft_frame_info) */
  int num_visible;         /* markers used as observed, after the outlier test */
  int num_outliers;        /* visible markers rejected as inconsistent with the hand */
  int alignment_rejected;  /* 1: the alignment markers fit no template: the pose is held */
  int num_angles_clamped;  /* predicted angles that were outside the joint limits */
  int num_filled_limited;  /* filled markers pulled back within reach of the hand */
  ft_track_state state;    /* as ft_tracker_state */
  double timestamp_s;      /* of the last update */
  int64_t frame_index;     /* updates before the last one since create / reset (-1: none yet) */
  double alignment_rms_m;  /* RMS residual of the rigid fit of the observed markers to the
                              template (m) in the last tracked frame */
  int num_predicted;       /* markers whose position was filled by the predictor */
  int num_alignment_visible;       /* alignment (back-of-hand) markers observed */
  int pose_from_filled_alignment;  /* 1: tracked with fewer than 3 alignment markers observed:
                                      the wrist pose rests on filled ones */
} ft_frame_info;

typedef enum ft_hand_side { FT_HAND_LEFT = 0, FT_HAND_RIGHT = 1 } ft_hand_side;
typedef enum ft_axis { FT_AXIS_X = 0, FT_AXIS_Y = 1, FT_AXIS_Z = 2 } ft_axis;

/* The frames and units of everything the tracker reports. */
typedef struct ft_conventions {
  size_t struct_size;       /* sizeof(ft_conventions) */
  int right_handed;         /* 1: world, hand and bone frames are right-handed */
  ft_axis up_axis;          /* +Z: fingertrack's files; the tracker itself uses no up direction */
  double metres_per_unit;   /* 1: lengths in metres */
  double radians_per_unit;  /* 1: angles in radians */
  double seconds_per_unit;  /* 1: timestamps in seconds */
  int quaternion_wxyz;      /* 1: quaternions are (w, x, y, z) */
  ft_hand_side hand_side;   /* the model's hand */
  /* In the hand frame H (the wrist joint, bone 0): unit axes from the wrist to the fingers
   * and across the palm, as the hand model defines them (0 when it has none). */
  float finger_axis_H[3];
  float across_palm_axis_H[3];
} ft_conventions;

typedef enum ft_engine {
  FT_ENGINE_UNITY = 1,  /* left-handed, +Y up, metres */
  FT_ENGINE_UNREAL = 2  /* left-handed, +Z up, centimetres */
} ft_engine;

/* "0.2.2", and 202 (MAJOR * 10000 + MINOR * 100 + PATCH) for this library. */
FT_API const char* ft_version(void);
FT_API int ft_version_number(void);
FT_API const char* ft_status_string(ft_status status);

/* Fills the defaults (and struct_size). */
FT_API void ft_tracker_options_init(ft_tracker_options* options);
/* Zeroes *info and sets struct_size. */
FT_API void ft_frame_info_init(ft_frame_info* info);

/* Loads a model file (.pt from `fingertrack export`). options may be NULL (defaults); its
 * struct_size must be set. On failure *out is NULL and ft_last_error_message(NULL) explains.
 * A model file written by an older fingertrack (before weights.bin) is refused with a message
 * saying to re-export it. */
FT_API ft_status ft_tracker_create(const char* model_path, const ft_tracker_options* options,
                                   ft_tracker** out);
/* The same from the bytes of a model file in memory (an asset in a pak / APK); data is only
 * read during the call. */
FT_API ft_status ft_tracker_create_from_memory(const void* data, size_t size,
                                               const ft_tracker_options* options,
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
/* 1 for an alignment marker (rigid, on the back of the hand: the wrist pose comes from them),
 * 0 for another marker, -1 when the index is out of range. */
FT_API int ft_tracker_is_alignment_marker(const ft_tracker* tracker, int marker);

/* Skeleton (the model file's hand model; none for a model without one or a marker-only
 * model: 0 bones). The hand of the model. */
FT_API ft_hand_side ft_tracker_hand_side(const ft_tracker* tracker);
/* Parent bone index (parents come before children; -1 for the root, bone 0), or -2 when the
 * index is out of range. */
FT_API int ft_tracker_bone_parent(const ft_tracker* tracker, int bone);
/* Each array n_bones long (or NULL to skip): parents (-1 for the root), rest offsets (3 floats
 * per bone: the joint's position in the parent frame, metres) and rest rotations (4 floats,
 * (w, x, y, z): the local rotation R_PB at zero angles). */
FT_API ft_status ft_tracker_get_skeleton(const ft_tracker* tracker, int* parents,
                                         float* rest_offsets, float* rest_rotations_wxyz,
                                         int n_bones);
/* The bone that joint angle `joint` rotates, and the axis (FT_AXIS_*) of its joint frame it
 * rotates about; -1 when out of range or without hand model. A bone's local rotation is
 * R_PB = rest rotation * R_axis0(angle0) * R_axis1(angle1) * ... in joint order. */
FT_API int ft_tracker_joint_bone(const ft_tracker* tracker, int joint);
FT_API int ft_tracker_joint_axis(const ft_tracker* tracker, int joint);
/* Frames and units (see Conventions above). */
FT_API ft_status ft_tracker_get_conventions(const ft_tracker* tracker, ft_conventions* out);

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
/* info->struct_size must be set (ft_frame_info_init); fills the fields that fit in it. */
FT_API ft_status ft_tracker_get_frame_info(const ft_tracker* tracker, ft_frame_info* info);
/* Joint limits (radians, joint order, n_joints each) that every reported angle is within;
 * -INFINITY / +INFINITY when the model file has no hand model (angles not limited). */
FT_API ft_status ft_tracker_get_joint_limits(const ft_tracker* tracker, float* lower,
                                             float* upper, int n_joints);

/* fingertrack's right-handed frame, whose up axis is up_axis (FT_AXIS_Z for fingertrack's
 * files, FT_AXIS_Y for Y-up capture software), to the engine's left-handed frame and back.
 * The up axis becomes the engine's up axis; Unity: (x, y, z) -> (x, z, y) from Z up,
 * (x, y, -z) from Y up; Unreal: (x, -y, z) * 100 from Z up, (x, z, y) * 100 from Y up.
 * Rotations (w, x, y, z) -> (w, -M (x, y, z)) with the same axis map M (no scale). Poses:
 * both. in and out may be the same array. FT_ERROR_INVALID_ARGUMENT for an unknown engine,
 * an up axis other than Y or Z, or a NULL array. */
FT_API ft_status ft_position_to_engine(ft_engine engine, ft_axis up_axis, const float in[3],
                                       float out[3]);
FT_API ft_status ft_position_from_engine(ft_engine engine, ft_axis up_axis, const float in[3],
                                         float out[3]);
FT_API ft_status ft_rotation_to_engine(ft_engine engine, ft_axis up_axis, const float in_wxyz[4],
                                       float out_wxyz[4]);
FT_API ft_status ft_rotation_from_engine(ft_engine engine, ft_axis up_axis,
                                         const float in_wxyz[4], float out_wxyz[4]);
FT_API ft_status ft_pose_to_engine(ft_engine engine, ft_axis up_axis, const float in_pose7[7],
                                   float out_pose7[7]);

#ifdef __cplusplus
}
#endif

#endif /* FINGERTRACK_RUNTIME_FINGERTRACK_H */
