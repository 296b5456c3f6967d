// Writes the data the C API test and the C example run on: the reference models converted to
// a model file (and the same with a random GRU marker net), and a short synthetic session as CSV ("time,<marker>.x,.y,.z,...", metres,
// empty cells where a marker is missing: the layout `fingertrack` writes for marker tables).
// Usage: ft_runtime_c_test_data REFERENCE_DIR OUT_DIR [HAND_MODEL.toml]
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "fingertrack/core/files.h"
#include "fingertrack/runtime/model_bundle.h"
#include "fingertrack/runtime/reference_model.h"
#include "random_nets.h"

int main(int argc, char** argv) {
  using namespace fingertrack;
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s REFERENCE_DIR OUT_DIR [HAND_MODEL.toml]\n", argv[0]);
    return 2;
  }
  try {
    const std::string ref = argv[1], out = argv[2];
    const std::string hand_path =
        argc > 3 ? argv[3] : std::string(FT_SOURCE_DIR) + "/configs/hand/pavllo2018.toml";
    std::filesystem::create_directories(out);
    const runtime::ModelBundle b = runtime::load_reference_model(ref, core::read_text_file(hand_path), hand_path);
    runtime::save_model_file(out + "/reference.pt", b);
    // The same marker network as a marker-only model (no joint net, no angles).
    runtime::ModelBundle markers_only = b;
    markers_only.joint_net = runtime::Mlp();
    markers_only.joint_norm = runtime::Normalization();
    markers_only.joint_names.clear();
    runtime::save_model_file(out + "/markers_only.pt", markers_only);
    // The reference joint net behind a random recurrent marker net of the default size (one
    // GRU layer of 128): the stateful path through the C API.
    runtime::save_model_file(out + "/gru.pt", testing::with_random_gru(b, {128}, 12));

    // 2 s at 60 fps: the template moving and turning, the index tip flexing; the index tip
    // hidden for 0.5 s and nearly everything hidden for a few frames (held pose).
    std::ostringstream csv;
    csv << "time";
    for (const std::string& n : b.marker_names) csv << "," << n << ".x," << n << ".y," << n << ".z";
    csv << "\n";
    const int T = 120, M = b.num_markers();
    for (int t = 0; t < T; ++t) {
      const double s = t / 60.0;
      const Eigen::Matrix3d R =
          Eigen::AngleAxisd(0.6 * std::sin(s), Eigen::Vector3d(0.3, 1.0, 0.2).normalized())
              .toRotationMatrix();
      const Eigen::Vector3d p0(0.1 * s, 1.2 + 0.05 * std::sin(3 * s), 0.3);
      csv << s;
      for (int m = 0; m < M; ++m) {
        Eigen::Vector3d o = b.template_H.col(m).cast<double>();
        if (b.marker_names[m] == "LMIF") o += Eigen::Vector3d(0.01, 0.015, 0.0) * std::sin(2 * s);
        const bool hidden = (b.marker_names[m] == "LMIF" && t >= 30 && t < 60) ||
                            (t >= 80 && t < 84 && m >= 2);
        const Eigen::Vector3d w = R * o + p0;
        for (int k = 0; k < 3; ++k) {
          csv << ",";
          if (!hidden) {
            char buf[32];
            std::snprintf(buf, sizeof buf, "%.9g", w[k]);
            csv << buf;
          }
        }
      }
      csv << "\n";
    }
    core::write_text_file_atomic(out + "/session.csv", csv.str());
    std::printf("wrote %s/reference.pt, markers_only.pt, gru.pt and session.csv (%d frames)\n", out.c_str(), T);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ft_runtime_c_test_data: error: %s\n", e.what());
    return 1;
  }
}
