/* Minimal use of the fingertrack C API: load a model, feed a recorded session frame by frame
 * and print the wrist pose and a few joint angles.
 *
 *   track_session MODEL.pt SESSION.csv
 *
 * SESSION.csv: "time,<marker>.x,<marker>.y,<marker>.z,..." in metres, empty cells where a
 * marker is missing. The columns may come in any order; every marker of the model must be
 * there (the names are matched).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fingertrack/runtime/fingertrack.h"
#include "marker_csv.h"

int main(int argc, char** argv) {
  ft_tracker* tracker = NULL;
  marker_csv csv;
  char err[512];
  int n_markers, n_joints, t, m, tracked = 0, held = 0, status = 1;
  int* column = NULL;
  float *positions = NULL, *angles = NULL;
  uint8_t* visible = NULL;
  float pose[7];

  if (argc != 3) {
    fprintf(stderr, "usage: %s MODEL.pt SESSION.csv\n", argv[0]);
    return 2;
  }
  if (ft_tracker_create(argv[1], NULL, &tracker) != FT_OK) {
    fprintf(stderr, "error: %s\n", ft_last_error_message(NULL));
    return 1;
  }
  if (marker_csv_read(argv[2], &csv, err, sizeof err) != 0) {
    fprintf(stderr, "error: %s\n", err);
    ft_tracker_destroy(tracker);
    return 1;
  }
  n_markers = ft_tracker_num_markers(tracker);
  n_joints = ft_tracker_num_joints(tracker);
  printf("fingertrack %s: %d markers, %d joint angles, %d frames\n", ft_version(), n_markers,
         n_joints, csv.n_frames);

  /* Model marker i <- CSV marker column[i]. */
  column = (int*)malloc(sizeof(int) * (size_t)n_markers);
  for (m = 0; m < n_markers; ++m) {
    int c;
    column[m] = -1;
    for (c = 0; c < csv.n_markers; ++c)
      if (strcmp(csv.names[c], ft_tracker_marker_name(tracker, m)) == 0) column[m] = c;
    if (column[m] < 0) {
      fprintf(stderr, "error: %s has no marker %s\n", argv[2], ft_tracker_marker_name(tracker, m));
      goto done;
    }
  }
  positions = (float*)malloc(sizeof(float) * 3 * (size_t)n_markers);
  visible = (uint8_t*)malloc((size_t)n_markers);
  angles = (float*)malloc(sizeof(float) * (size_t)n_joints);

  for (t = 0; t < csv.n_frames; ++t) {
    for (m = 0; m < n_markers; ++m) {
      const size_t src = (size_t)t * (size_t)csv.n_markers + (size_t)column[m];
      memcpy(positions + 3 * m, csv.positions + 3 * src, 3 * sizeof(float));
      visible[m] = csv.visible[src];
    }
    if (ft_tracker_update(tracker, csv.time[t], positions, visible, n_markers) != FT_OK) {
      fprintf(stderr, "error: frame %d: %s\n", t, ft_last_error_message(tracker));
      goto done;
    }
    ft_tracker_get_wrist_pose(tracker, pose);
    ft_tracker_get_angles(tracker, angles, n_joints);
    switch (ft_tracker_state(tracker)) {
      case FT_STATE_TRACKED: ++tracked; break;
      case FT_STATE_HELD: ++held; break;
      default: break;
    }
    if (t % 20 == 0 || ft_tracker_state(tracker) != FT_STATE_TRACKED)
      printf("t=%.3f %-8s wrist (%.3f %.3f %.3f) q(%.3f %.3f %.3f %.3f)  %s=%.1f deg\n",
             csv.time[t], ft_tracker_state(tracker) == FT_STATE_TRACKED ? "tracked" : "held",
             pose[0], pose[1], pose[2], pose[3], pose[4], pose[5], pose[6],
             ft_tracker_joint_name(tracker, 1), angles[1] * 57.29578f);
  }
  printf("tracked %d of %d frames (%d held)\n", tracked, csv.n_frames, held);
  status = 0;
done:
  free(column);
  free(positions);
  free(visible);
  free(angles);
  marker_csv_free(&csv);
  ft_tracker_destroy(tracker);
  return status;
}
