/* The parts of the C API a game engine drives, from C: versions, struct sizes, every option,
 * loading from memory, frame info (timestamps, residual, hidden back of the hand), the
 * skeleton and conventions, the Unity / Unreal conversions, and trackers created and run on
 * two threads at once.
 *   test_runtime_c_engine MODEL.pt SESSION.csv   (written by ft_runtime_c_test_data)
 */
#include <math.h>
#include <pthread.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fingertrack/runtime/fingertrack.h"
#include "marker_csv.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static int g_failures = 0;
#define CHECK(cond)                                                              \
  do {                                                                           \
    if (!(cond)) {                                                               \
      fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);   \
      ++g_failures;                                                              \
    }                                                                            \
  } while (0)

static marker_csv g_csv;

static void* read_file(const char* path, size_t* size) {
  FILE* f = fopen(path, "rb");
  void* data = NULL;
  long n;
  if (!f) return NULL;
  if (fseek(f, 0, SEEK_END) == 0 && (n = ftell(f)) > 0 && fseek(f, 0, SEEK_SET) == 0) {
    data = malloc((size_t)n);
    if (data && fread(data, 1, (size_t)n, f) != (size_t)n) {
      free(data);
      data = NULL;
    }
    *size = (size_t)n;
  }
  fclose(f);
  return data;
}

/* Runs the whole session; the angles of every frame into out (frames * J floats). */
static int run_session(ft_tracker* tr, float* out) {
  int t, M = ft_tracker_num_markers(tr), J = ft_tracker_num_joints(tr);
  for (t = 0; t < g_csv.n_frames; ++t) {
    if (ft_tracker_update(tr, g_csv.time[t], g_csv.positions + (size_t)t * 3 * (size_t)M,
                          g_csv.visible + (size_t)t * (size_t)M, M) != FT_OK)
      return 0;
    if (ft_tracker_get_angles(tr, out + (size_t)t * (size_t)J, J) != FT_OK) return 0;
  }
  return 1;
}

static void test_versions_and_options(const char* model) {
  char v[32];
  ft_tracker* tr = NULL;
  ft_tracker_options opt;
  struct {
    ft_tracker_options o;
    char newer_fields[24];
  } bigger;
  snprintf(v, sizeof v, "%d.%d.%d", FT_VERSION_MAJOR, FT_VERSION_MINOR, FT_VERSION_PATCH);
  CHECK(strcmp(ft_version(), v) == 0);
  CHECK(ft_version_number() == FT_VERSION_NUMBER);

  ft_tracker_options_init(&opt);
  CHECK(opt.struct_size == sizeof opt);
  CHECK(opt.decay_while_occluded == 0 && fabs(opt.max_finger_correction_rad - 2.0 * M_PI / 180.0) < 1e-12);
  /* A struct that was not initialized is refused, naming the remedy. */
  opt.struct_size = 0;
  CHECK(ft_tracker_create(model, &opt, &tr) == FT_ERROR_INVALID_ARGUMENT && tr == NULL);
  CHECK(strstr(ft_last_error_message(NULL), "struct_size is 0") != NULL);
  CHECK(strstr(ft_last_error_message(NULL), "ft_tracker_options_init") != NULL);
  /* A caller built against a newer header passes a larger struct: accepted. */
  memset(&bigger, 0x5A, sizeof bigger);
  ft_tracker_options_init(&bigger.o);
  bigger.o.struct_size = sizeof bigger;
  CHECK(ft_tracker_create(model, &bigger.o, &tr) == FT_OK);
  ft_tracker_destroy(tr);
  tr = NULL;
  /* A caller built against 0.2.0 passes the struct without use_classical_blend: accepted,
   * the field taken as its default. */
  ft_tracker_options_init(&opt);
  CHECK(opt.use_classical_blend == 1);
  CHECK(opt.hidden_offset_motion_scale_m == 0.1 && opt.hidden_offset_time_constant_s == 1.0);
  CHECK(opt.alignment_reanchor_s == 0.25);
  CHECK(opt.reentry_blend_while_hidden == 0);
  opt.struct_size = offsetof(ft_tracker_options, use_classical_blend);
  CHECK(ft_tracker_create(model, &opt, &tr) == FT_OK);
  ft_tracker_destroy(tr);
  tr = NULL;
  opt.struct_size = offsetof(ft_tracker_options, use_classical_blend) - 1;
  CHECK(ft_tracker_create(model, &opt, &tr) == FT_ERROR_INVALID_ARGUMENT && tr == NULL);
  /* The options that were not reachable before 0.2. */
  ft_tracker_options_init(&opt);
  opt.max_finger_correction_rad = 4.0;
  CHECK(ft_tracker_create(model, &opt, &tr) == FT_ERROR_INVALID_ARGUMENT);
  CHECK(strstr(ft_last_error_message(NULL), "max_finger_correction_rad") != NULL);
  ft_tracker_options_init(&opt);
  opt.decay_while_occluded = 1;
  opt.max_finger_correction_rad = M_PI;
  CHECK(ft_tracker_create(model, &opt, &tr) == FT_OK);
  ft_tracker_destroy(tr);
}

/* weight_precision: the default is the C++ one, an older (smaller) struct gets it, a value out of
 * range is refused naming the field, and half precision tracks the same session as float
 * within 2e-3 rad per angle (the weights move by <= 2^-11 relative; measured here: see the
 * printed figure). */
static void test_weight_precision(const char* model) {
  ft_tracker *f = NULL, *h = NULL;
  ft_tracker_options opt;
  int J, i;
  float *qf, *qh;
  double worst = 0.0;
  ft_tracker_options_init(&opt);
  CHECK(opt.weight_precision == FT_WEIGHTS_FLOAT);
  opt.weight_precision = 7;
  CHECK(ft_tracker_create(model, &opt, &f) == FT_ERROR_INVALID_ARGUMENT && f == NULL);
  CHECK(strstr(ft_last_error_message(NULL), "weight_precision is 7") != NULL);
  /* A struct that ends before the field (a caller built against an older header): not read. */
  opt.struct_size = offsetof(ft_tracker_options, weight_precision);
  CHECK(ft_tracker_create(model, &opt, &f) == FT_OK);
  ft_tracker_destroy(f);
  f = NULL;
  ft_tracker_options_init(&opt);
  CHECK(ft_tracker_create(model, &opt, &f) == FT_OK);
  opt.weight_precision = FT_WEIGHTS_HALF;
  CHECK(ft_tracker_create(model, &opt, &h) == FT_OK);
  if (!f || !h) return;
  J = ft_tracker_num_joints(f);
  qf = (float*)malloc(sizeof(float) * (size_t)J * (size_t)g_csv.n_frames);
  qh = (float*)malloc(sizeof(float) * (size_t)J * (size_t)g_csv.n_frames);
  CHECK(run_session(f, qf) && run_session(h, qh));
  for (i = 0; i < J * g_csv.n_frames; ++i) worst = fmax(worst, fabs((double)qf[i] - qh[i]));
  printf("weight precision: half vs float, largest angle difference %.3g rad\n", worst);
  CHECK(worst < 2e-3);
  free(qf);
  free(qh);
  ft_tracker_destroy(f);
  ft_tracker_destroy(h);
}

/* The bytes of the file in memory give the same tracker; bad bytes are a model error. */
static void test_memory(const char* model) {
  size_t size = 0;
  void* bytes = read_file(model, &size);
  ft_tracker *a = NULL, *b = NULL;
  int J, i, same = 1;
  float *qa, *qb;
  char junk[64];
  CHECK(bytes != NULL);
  if (!bytes) return;
  CHECK(ft_tracker_create_from_memory(bytes, size, NULL, &a) == FT_OK);
  memset(bytes, 0, size); /* the tracker keeps no pointer into the buffer */
  free(bytes);
  CHECK(ft_tracker_create(model, NULL, &b) == FT_OK);
  if (!a || !b) return;
  J = ft_tracker_num_joints(a);
  qa = (float*)malloc(sizeof(float) * (size_t)J * (size_t)g_csv.n_frames);
  qb = (float*)malloc(sizeof(float) * (size_t)J * (size_t)g_csv.n_frames);
  CHECK(run_session(a, qa) && run_session(b, qb));
  for (i = 0; i < J * g_csv.n_frames; ++i) same = same && qa[i] == qb[i];
  CHECK(same);
  free(qa);
  free(qb);
  ft_tracker_destroy(a);
  ft_tracker_destroy(b);
  a = NULL;
  memset(junk, 'x', sizeof junk);
  CHECK(ft_tracker_create_from_memory(junk, sizeof junk, NULL, &a) == FT_ERROR_MODEL && a == NULL);
  CHECK(strstr(ft_last_error_message(NULL), "model in memory (64 bytes)") != NULL);
  CHECK(ft_tracker_create_from_memory(NULL, 10, NULL, &a) == FT_ERROR_INVALID_ARGUMENT);
  CHECK(ft_tracker_create_from_memory(junk, 0, NULL, &a) == FT_ERROR_MODEL);
}

/* Frame info: timestamps, frame index, the fit residual; all alignment markers hidden. */
static void test_frame_info(const char* model) {
  ft_tracker* tr = NULL;
  ft_frame_info info;
  int t, m, M, n_align = 0, filled_frames = 0;
  float pose_seen[7], pose_filled[7], p[3 * 64];
  uint8_t vis[64];
  CHECK(ft_tracker_create(model, NULL, &tr) == FT_OK);
  if (!tr) return;
  M = ft_tracker_num_markers(tr);
  for (m = 0; m < M; ++m) n_align += ft_tracker_is_alignment_marker(tr, m) == 1;
  CHECK(n_align == 3 && ft_tracker_is_alignment_marker(tr, M) == -1);
  memset(&info, 0, sizeof info);
  CHECK(ft_tracker_get_frame_info(tr, &info) == FT_ERROR_INVALID_ARGUMENT);
  CHECK(strstr(ft_last_error_message(tr), "ft_frame_info_init") != NULL);
  ft_frame_info_init(&info);
  CHECK(ft_tracker_get_frame_info(tr, &info) == FT_OK);
  CHECK(info.frame_index == -1 && info.state == FT_STATE_NO_POSE);
  for (t = 0; t < g_csv.n_frames; ++t) {
    const uint8_t* v = g_csv.visible + (size_t)t * (size_t)M;
    int n_vis = 0;
    for (m = 0; m < M; ++m) n_vis += v[m];
    CHECK(ft_tracker_update(tr, g_csv.time[t], g_csv.positions + (size_t)t * 3 * (size_t)M, v, M) == FT_OK);
    CHECK(ft_tracker_get_frame_info(tr, &info) == FT_OK);
    CHECK(info.struct_size == sizeof info);
    CHECK(info.timestamp_s == g_csv.time[t] && info.frame_index == t);
    CHECK(info.state == ft_tracker_state(tr));
    if (info.state == FT_STATE_TRACKED) {
      /* The session moves the template rigidly, the index tip a little. */
      CHECK(isfinite(info.alignment_rms_m) && info.alignment_rms_m >= 0 && info.alignment_rms_m < 0.01);
      CHECK(info.num_visible == n_vis && info.num_predicted == M - n_vis);
      CHECK(info.num_alignment_visible == 3 && info.pose_from_filled_alignment == 0);
    }
  }
  /* One frame with every marker, then the same frame with the back of the hand hidden: still
   * tracked from the other markers, and the frame info says the pose rests on filled ones. */
  memcpy(p, g_csv.positions, sizeof(float) * 3 * (size_t)M);
  for (m = 0; m < M; ++m) vis[m] = 1;
  CHECK(ft_tracker_reset(tr) == FT_OK);
  CHECK(ft_tracker_update(tr, 0.0, p, vis, M) == FT_OK);
  CHECK(ft_tracker_get_wrist_pose(tr, pose_seen) == FT_OK);
  for (m = 0; m < M; ++m)
    if (ft_tracker_is_alignment_marker(tr, m) == 1) vis[m] = 0;
  for (t = 1; t <= 5; ++t) {
    CHECK(ft_tracker_update(tr, 0.01 * t, p, vis, M) == FT_OK);
    CHECK(ft_tracker_get_frame_info(tr, &info) == FT_OK);
    CHECK(info.state == FT_STATE_TRACKED);
    CHECK(info.num_alignment_visible == 0 && info.num_predicted == 3);
    filled_frames += info.pose_from_filled_alignment;
  }
  CHECK(filled_frames == 5);
  CHECK(ft_tracker_get_wrist_pose(tr, pose_filled) == FT_OK);
  /* Same markers, the hand did not move: the offsets keep the filled back of the hand where
   * it was seen, so the wrist stays put. */
  for (m = 0; m < 3; ++m) CHECK(fabsf(pose_filled[m] - pose_seen[m]) < 0.005f);
  printf("back of the hand hidden: wrist moved %.2f mm\n",
         1000.0 * sqrt(pow(pose_filled[0] - pose_seen[0], 2) + pow(pose_filled[1] - pose_seen[1], 2) +
                       pow(pose_filled[2] - pose_seen[2], 2)));
  ft_tracker_destroy(tr);
}

static void test_skeleton(const char* model) {
  ft_tracker* tr = NULL;
  ft_conventions c;
  int B, J, b, j, parents[64];
  float offsets[3 * 64], rest[4 * 64];
  CHECK(ft_tracker_create(model, NULL, &tr) == FT_OK);
  if (!tr) return;
  B = ft_tracker_num_bones(tr);
  J = ft_tracker_num_joints(tr);
  CHECK(B > 15 && B <= 64);
  /* The reference template read in right-handed coordinates is a right hand
   * (configs/hand/pavllo2018.toml). */
  CHECK(ft_tracker_hand_side(tr) == FT_HAND_RIGHT);
  CHECK(ft_tracker_get_skeleton(tr, parents, offsets, rest, B) == FT_OK);
  CHECK(ft_tracker_get_skeleton(tr, parents, NULL, NULL, B) == FT_OK);
  CHECK(ft_tracker_get_skeleton(tr, parents, offsets, rest, B + 1) == FT_ERROR_INVALID_ARGUMENT);
  CHECK(parents[0] == -1 && ft_tracker_bone_parent(tr, 0) == -1 && ft_tracker_bone_parent(tr, B) == -2);
  for (b = 1; b < B; ++b) {
    const float* q = rest + 4 * b;
    CHECK(parents[b] >= 0 && parents[b] < b && ft_tracker_bone_parent(tr, b) == parents[b]);
    CHECK(fabsf(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] - 1.0f) < 1e-5f);
    CHECK(sqrtf(offsets[3 * b] * offsets[3 * b] + offsets[3 * b + 1] * offsets[3 * b + 1] +
                offsets[3 * b + 2] * offsets[3 * b + 2]) < 0.15f); /* a hand's bones */
  }
  /* Every angle rotates a bone about an axis of its joint frame; "index1.x" about x. */
  for (j = 0; j < J; ++j) {
    const char* name = ft_tracker_joint_name(tr, j);
    const int bone = ft_tracker_joint_bone(tr, j), axis = ft_tracker_joint_axis(tr, j);
    CHECK(bone > 0 && bone < B && axis >= 0 && axis <= 2);
    CHECK(strncmp(name, ft_tracker_bone_name(tr, bone), strlen(ft_tracker_bone_name(tr, bone))) == 0);
    CHECK(name[strlen(name) - 1] == "xyz"[axis]);
  }
  CHECK(ft_tracker_joint_bone(tr, J) == -1 && ft_tracker_joint_axis(tr, -1) == -1);
  memset(&c, 0, sizeof c);
  CHECK(ft_tracker_get_conventions(tr, &c) == FT_ERROR_INVALID_ARGUMENT);
  c.struct_size = sizeof c;
  CHECK(ft_tracker_get_conventions(tr, &c) == FT_OK);
  CHECK(c.right_handed == 1 && c.up_axis == FT_AXIS_Z && c.metres_per_unit == 1.0 &&
        c.radians_per_unit == 1.0 && c.seconds_per_unit == 1.0 && c.quaternion_wxyz == 1 &&
        c.hand_side == ft_tracker_hand_side(tr));
  CHECK(fabsf(c.finger_axis_H[0] * c.finger_axis_H[0] + c.finger_axis_H[1] * c.finger_axis_H[1] +
              c.finger_axis_H[2] * c.finger_axis_H[2] - 1.0f) < 1e-6f);
  ft_tracker_destroy(tr);
}

/* Hamilton product rotation of v by the unit quaternion q = (w, x, y, z). */
static void rotate(const float* q, const float* v, float* out) {
  const float w = q[0], x = q[1], y = q[2], z = q[3];
  const float tx = 2 * (y * v[2] - z * v[1]), ty = 2 * (z * v[0] - x * v[2]), tz = 2 * (x * v[1] - y * v[0]);
  out[0] = v[0] + w * tx + (y * tz - z * ty);
  out[1] = v[1] + w * ty + (z * tx - x * tz);
  out[2] = v[2] + w * tz + (x * ty - y * tx);
}

/* Converting commutes with rotating: M (R p) = R' (M p), for both engines and up axes, with
 * the engine's own (same) quaternion formula; the inverse conversions undo them. */
static void test_conversions(void) {
  const ft_engine engines[2] = {FT_ENGINE_UNITY, FT_ENGINE_UNREAL};
  const ft_axis ups[2] = {FT_AXIS_Z, FT_AXIS_Y};
  float q[4] = {0.8f, 0.2f, -0.4f, 0.4f}, p[3] = {0.3f, -1.2f, 0.7f}, n;
  int e, u, k;
  n = sqrtf(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (k = 0; k < 4; ++k) q[k] /= n;
  for (e = 0; e < 2; ++e)
    for (u = 0; u < 2; ++u) {
      float rp[3], m_rp[3], mp[3], mq[4], rq_mp[3], back[3], qback[4], pose[7], mpose[7], det;
      rotate(q, p, rp);
      CHECK(ft_position_to_engine(engines[e], ups[u], rp, m_rp) == FT_OK);
      CHECK(ft_position_to_engine(engines[e], ups[u], p, mp) == FT_OK);
      CHECK(ft_rotation_to_engine(engines[e], ups[u], q, mq) == FT_OK);
      rotate(mq, mp, rq_mp);
      for (k = 0; k < 3; ++k) CHECK(fabsf(m_rp[k] - rq_mp[k]) < 1e-4f * (e == 1 ? 100.0f : 1.0f));
      CHECK(ft_position_from_engine(engines[e], ups[u], mp, back) == FT_OK);
      CHECK(ft_rotation_from_engine(engines[e], ups[u], mq, qback) == FT_OK);
      for (k = 0; k < 3; ++k) CHECK(fabsf(back[k] - p[k]) < 1e-6f);
      for (k = 0; k < 4; ++k) CHECK(fabsf(qback[k] - q[k]) < 1e-7f);
      /* The engine's up axis receives the source's up axis. */
      {
        float up_src[3] = {0, 0, 0}, up_dst[3];
        up_src[ups[u]] = 1.0f;
        CHECK(ft_position_to_engine(engines[e], ups[u], up_src, up_dst) == FT_OK);
        CHECK(up_dst[engines[e] == FT_ENGINE_UNITY ? 1 : 2] == (engines[e] == FT_ENGINE_UNITY ? 1.0f : 100.0f));
      }
      /* A mirror: the axis map's determinant is -1 (left-handed). */
      {
        float ex[3] = {1, 0, 0}, ey[3] = {0, 1, 0}, ez[3] = {0, 0, 1}, a[3], b[3], c[3];
        ft_position_to_engine(engines[e], ups[u], ex, a);
        ft_position_to_engine(engines[e], ups[u], ey, b);
        ft_position_to_engine(engines[e], ups[u], ez, c);
        det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
              a[2] * (b[0] * c[1] - b[1] * c[0]);
        CHECK(det < 0);
      }
      memcpy(pose, p, sizeof p);
      memcpy(pose + 3, q, sizeof q);
      CHECK(ft_pose_to_engine(engines[e], ups[u], pose, mpose) == FT_OK);
      for (k = 0; k < 3; ++k) CHECK(mpose[k] == mp[k]);
      for (k = 0; k < 4; ++k) CHECK(mpose[3 + k] == mq[k]);
      CHECK(ft_pose_to_engine(engines[e], ups[u], pose, pose) == FT_OK && pose[0] == mpose[0]);
    }
  CHECK(ft_position_to_engine((ft_engine)7, FT_AXIS_Z, p, p) == FT_ERROR_INVALID_ARGUMENT);
  CHECK(ft_position_to_engine(FT_ENGINE_UNITY, FT_AXIS_X, p, p) == FT_ERROR_INVALID_ARGUMENT);
  CHECK(strstr(ft_last_error_message(NULL), "up axis") != NULL);
  CHECK(ft_rotation_to_engine(FT_ENGINE_UNITY, FT_AXIS_Z, NULL, q) == FT_ERROR_INVALID_ARGUMENT);
}

/* Two threads create a tracker each at the same time and run the session: the same angles as
 * one tracker on the main thread. */
typedef struct {
  const char* model;
  float* angles;
  int ok;
} job;

static void* thread_main(void* arg) {
  job* j = (job*)arg;
  ft_tracker* tr = NULL;
  j->ok = ft_tracker_create(j->model, NULL, &tr) == FT_OK && run_session(tr, j->angles);
  ft_tracker_destroy(tr);
  return NULL;
}

static void test_threads(const char* model) {
  pthread_t th[2];
  job jobs[2];
  ft_tracker* tr = NULL;
  float* ref;
  int i, k, J, same = 1;
  CHECK(ft_tracker_create(model, NULL, &tr) == FT_OK);
  if (!tr) return;
  J = ft_tracker_num_joints(tr);
  ref = (float*)malloc(sizeof(float) * (size_t)J * (size_t)g_csv.n_frames);
  CHECK(run_session(tr, ref));
  ft_tracker_destroy(tr);
  for (i = 0; i < 2; ++i) {
    jobs[i].model = model;
    jobs[i].angles = (float*)malloc(sizeof(float) * (size_t)J * (size_t)g_csv.n_frames);
    jobs[i].ok = 0;
    CHECK(pthread_create(&th[i], NULL, thread_main, &jobs[i]) == 0);
  }
  for (i = 0; i < 2; ++i) {
    pthread_join(th[i], NULL);
    CHECK(jobs[i].ok);
    for (k = 0; k < J * g_csv.n_frames; ++k) same = same && jobs[i].angles[k] == ref[k];
    free(jobs[i].angles);
  }
  CHECK(same);
  free(ref);
}

int main(int argc, char** argv) {
  char err[512];
  if (argc != 3) {
    fprintf(stderr, "usage: %s MODEL.pt SESSION.csv\n", argv[0]);
    return 2;
  }
  if (marker_csv_read(argv[2], &g_csv, err, sizeof err) != 0) {
    fprintf(stderr, "%s\n", err);
    return 1;
  }
  test_versions_and_options(argv[1]);
  test_memory(argv[1]);
  test_weight_precision(argv[1]);
  test_frame_info(argv[1]);
  test_skeleton(argv[1]);
  test_conversions();
  test_threads(argv[1]);
  marker_csv_free(&g_csv);
  if (g_failures) {
    fprintf(stderr, "%d check(s) failed\n", g_failures);
    return 1;
  }
  printf("c_api_engine_test: all checks passed\n");
  return 0;
}
