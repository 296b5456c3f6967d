/* The fingertrack C API exercised from C: error codes and messages, a recorded session frame
 * by frame, held poses, getters, bad input.
 *   test_runtime_c MODEL.pt SESSION.csv [MARKERS_ONLY.pt]   (written by ft_runtime_c_test_data)
 * MARKERS_ONLY.pt: the same marker network without a joint net (no angles reported).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fingertrack/runtime/fingertrack.h"
#include "marker_csv.h"

static int g_failures = 0;
#define CHECK(cond)                                                      \
  do {                                                                   \
    if (!(cond)) {                                                       \
      fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
      ++g_failures;                                                      \
    }                                                                    \
  } while (0)

static int all_finite(const float* v, int n) {
  int i;
  for (i = 0; i < n; ++i)
    if (!isfinite(v[i])) return 0;
  return 1;
}

int main(int argc, char** argv) {
  ft_tracker* tr = NULL;
  ft_tracker_options opt;
  marker_csv csv;
  char err[512];
  int M, J, B, t, tracked = 0, held = 0;
  float pose[7], angles[64], pos[3 * 64], quats[4 * 64];
  uint8_t predicted[64], visible[64];
  if (argc != 3 && argc != 4) {
    fprintf(stderr, "usage: %s MODEL.pt SESSION.csv [MARKERS_ONLY.pt]\n", argv[0]);
    return 2;
  }

  /* Failures before there is a handle: thread-local message. */
  CHECK(ft_tracker_create("/nonexistent/model.pt", NULL, &tr) == FT_ERROR_MODEL);
  CHECK(tr == NULL);
  CHECK(strstr(ft_last_error_message(NULL), "/nonexistent/model.pt") != NULL);
  CHECK(ft_tracker_create(argv[2], NULL, &tr) == FT_ERROR_MODEL); /* a CSV is not a model */
  CHECK(strstr(ft_last_error_message(NULL), "not a TorchScript") != NULL);
  CHECK(ft_tracker_create(NULL, NULL, &tr) == FT_ERROR_INVALID_ARGUMENT);
  CHECK(ft_tracker_create(argv[1], NULL, NULL) == FT_ERROR_INVALID_ARGUMENT);
  ft_tracker_options_init(&opt);
  CHECK(opt.use_offsets == 1 && fabs(opt.offset_decay_m_per_s - 0.25) < 1e-12 &&
        fabs(opt.offset_cap_m - 0.1) < 1e-12);
  opt.offset_cap_m = -1.0;
  CHECK(ft_tracker_create(argv[1], &opt, &tr) == FT_ERROR_INVALID_ARGUMENT);
  CHECK(strstr(ft_last_error_message(NULL), "offset_cap_m") != NULL);
  CHECK(strcmp(ft_status_string(FT_ERROR_INPUT), "input error") == 0);
  CHECK(ft_tracker_update(NULL, 0.0, pos, visible, 9) == FT_ERROR_INVALID_ARGUMENT);
  CHECK(ft_tracker_state(NULL) == FT_STATE_NO_POSE);

  ft_tracker_options_init(&opt);
  CHECK(ft_tracker_create(argv[1], &opt, &tr) == FT_OK);
  CHECK(tr != NULL);
  CHECK(strcmp(ft_last_error_message(NULL), "") == 0);
  if (!tr) return 1;
  M = ft_tracker_num_markers(tr);
  J = ft_tracker_num_joints(tr);
  B = ft_tracker_num_bones(tr);
  CHECK(M == 9 && J == 26 && B > 15 && B <= 64);
  CHECK(strcmp(ft_tracker_marker_name(tr, 0), "LEHAR") == 0);
  CHECK(strcmp(ft_tracker_joint_name(tr, 0), "index1.x") == 0);
  CHECK(ft_tracker_marker_name(tr, M) == NULL && ft_tracker_joint_name(tr, -1) == NULL);
  CHECK(ft_tracker_bone_name(tr, 0) != NULL && ft_tracker_bone_name(tr, B) == NULL);
  CHECK(ft_tracker_state(tr) == FT_STATE_NO_POSE);

  if (marker_csv_read(argv[2], &csv, err, sizeof err) != 0) {
    fprintf(stderr, "%s\n", err);
    return 1;
  }
  CHECK(csv.n_markers == M);
  for (t = 0; t < csv.n_frames; ++t) {
    const float* p = csv.positions + (size_t)t * (size_t)M * 3;
    const uint8_t* v = csv.visible + (size_t)t * (size_t)M;
    int m;
    CHECK(ft_tracker_update(tr, csv.time[t], p, v, M) == FT_OK);
    CHECK(ft_tracker_get_wrist_pose(tr, pose) == FT_OK);
    CHECK(ft_tracker_get_angles(tr, angles, J) == FT_OK);
    CHECK(ft_tracker_get_markers(tr, pos, predicted, M) == FT_OK);
    CHECK(ft_tracker_get_bone_rotations(tr, quats, B) == FT_OK);
    CHECK(all_finite(pose, 7) && all_finite(angles, J) && all_finite(pos, 3 * M) &&
          all_finite(quats, 4 * B));
    CHECK(fabs(pose[3] * pose[3] + pose[4] * pose[4] + pose[5] * pose[5] + pose[6] * pose[6] - 1) <
          1e-5);
    for (m = 0; m < M; ++m) CHECK(predicted[m] == !v[m]);
    if (ft_tracker_state(tr) == FT_STATE_TRACKED) ++tracked;
    if (ft_tracker_state(tr) == FT_STATE_HELD) ++held;
    /* The session hides all but two markers for frames 80..83. */
    if (t >= 80 && t < 84) CHECK(ft_tracker_state(tr) == FT_STATE_HELD);
  }
  CHECK(held == 4);
  CHECK(tracked == csv.n_frames - 4);

  /* Bad frames: wrong marker count, time going backwards; the handle keeps working. */
  memcpy(pos, csv.positions, sizeof(float) * 3 * (size_t)M);
  memcpy(visible, csv.visible, (size_t)M);
  CHECK(ft_tracker_update(tr, 100.0, pos, visible, M - 1) == FT_ERROR_INPUT);
  CHECK(strstr(ft_last_error_message(tr), "markers given") != NULL);
  CHECK(ft_tracker_update(tr, 0.0, pos, visible, M) == FT_ERROR_INPUT);
  CHECK(strstr(ft_last_error_message(tr), "backwards") != NULL);
  CHECK(ft_tracker_update(tr, 100.0, pos, NULL, M) == FT_ERROR_INVALID_ARGUMENT);
  CHECK(ft_tracker_update(tr, 100.0, pos, visible, M) == FT_OK);
  CHECK(strcmp(ft_last_error_message(tr), "") == 0);
  /* NaN claimed visible: never NaN out. */
  pos[3 * 5] = NAN;
  pos[3 * 6 + 2] = INFINITY;
  CHECK(ft_tracker_update(tr, 100.01, pos, visible, M) == FT_OK);
  CHECK(ft_tracker_get_markers(tr, pos, predicted, M) == FT_OK);
  CHECK(predicted[5] == 1 && predicted[6] == 1 && all_finite(pos, 3 * M));
  CHECK(ft_tracker_get_angles(tr, angles, J) == FT_OK && all_finite(angles, J));
  /* Getters refuse wrong sizes and NULL. */
  CHECK(ft_tracker_get_angles(tr, angles, J + 1) == FT_ERROR_INVALID_ARGUMENT);
  CHECK(strstr(ft_last_error_message(tr), "joint count") != NULL);
  CHECK(ft_tracker_get_angles(tr, NULL, J) == FT_ERROR_INVALID_ARGUMENT);
  CHECK(ft_tracker_get_markers(tr, pos, predicted, M + 2) == FT_ERROR_INVALID_ARGUMENT);
  CHECK(ft_tracker_get_bone_rotations(tr, quats, B - 1) == FT_ERROR_INVALID_ARGUMENT);
  CHECK(ft_tracker_get_wrist_pose(tr, NULL) == FT_ERROR_INVALID_ARGUMENT);
  /* Reset: a new take may start at time 0 again. */
  CHECK(ft_tracker_reset(tr) == FT_OK);
  CHECK(ft_tracker_state(tr) == FT_STATE_NO_POSE);
  CHECK(ft_tracker_update(tr, 0.0, csv.positions, csv.visible, M) == FT_OK);
  CHECK(ft_tracker_state(tr) == FT_STATE_TRACKED);

  CHECK(ft_tracker_has_angles(tr) == 1);
  ft_tracker_destroy(tr);
  tr = NULL;

  /* A marker-only model: markers filled and the wrist pose given, no angles (a status). */
  if (argc == 4) {
    float ref_pos[3 * 64];
    ft_tracker* full = NULL;
    CHECK(ft_tracker_create(argv[3], NULL, &tr) == FT_OK);
    CHECK(ft_tracker_create(argv[1], NULL, &full) == FT_OK);
    if (!tr || !full) return 1;
    CHECK(ft_tracker_has_angles(tr) == 0 && ft_tracker_has_angles(NULL) == 0);
    CHECK(ft_tracker_num_markers(tr) == M && ft_tracker_num_joints(tr) == 0 &&
          ft_tracker_num_bones(tr) == 0);
    CHECK(strcmp(ft_status_string(FT_NO_ANGLES), "no angles (marker-only model)") == 0);
    for (t = 0; t < 40; ++t) {
      const float* p = csv.positions + (size_t)t * (size_t)M * 3;
      const uint8_t* v = csv.visible + (size_t)t * (size_t)M;
      int i;
      CHECK(ft_tracker_update(tr, csv.time[t], p, v, M) == FT_OK);
      CHECK(ft_tracker_update(full, csv.time[t], p, v, M) == FT_OK);
      CHECK(ft_tracker_state(tr) == FT_STATE_TRACKED);
      CHECK(ft_tracker_get_markers(tr, pos, predicted, M) == FT_OK && all_finite(pos, 3 * M));
      CHECK(ft_tracker_get_wrist_pose(tr, pose) == FT_OK && all_finite(pose, 7));
      /* Same marker network, same filled markers as the full model. */
      CHECK(ft_tracker_get_markers(full, ref_pos, NULL, M) == FT_OK);
      for (i = 0; i < 3 * M; ++i) CHECK(fabsf(pos[i] - ref_pos[i]) < 1e-6f);
      angles[0] = 42.0f;
      CHECK(ft_tracker_get_angles(tr, angles, 0) == FT_NO_ANGLES);
      CHECK(angles[0] == 42.0f);
      CHECK(ft_tracker_get_bone_rotations(tr, quats, 0) == FT_NO_ANGLES);
    }
    CHECK(strstr(ft_last_error_message(tr), "marker-only") != NULL);
    ft_tracker_destroy(full);
    ft_tracker_destroy(tr);
  }

  marker_csv_free(&csv);
  ft_tracker_destroy(NULL);
  if (g_failures) {
    fprintf(stderr, "%d check(s) failed\n", g_failures);
    return 1;
  }
  printf("c_api_test: all checks passed (%d frames, %d held)\n", tracked + held, held);
  return 0;
}
