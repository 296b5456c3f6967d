#include "fingertrack/eval/dataset.h"

#include <algorithm>

#include "fingertrack/core/error.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/session.h"

namespace fingertrack::eval {

namespace {
void check_not_empty(const io::Manifest& m, const std::string& split) {
  FT_CHECK_INPUT(!m.split(split).empty(), m.path, "no session in split '", split, "'");
}
}  // namespace

LoadedSplit load_split(const std::string& dataset, const std::string& split, AngleSource angles) {
  const io::Manifest m = io::read_manifest(dataset);
  LoadedSplit out;
  out.manifest_path = m.path;
  io::SessionVisitOptions vo;
  vo.read.imu = false;
  vo.read.pred = false;
  check_not_empty(m, split);
  io::for_each_session(m, split, [&](const io::ManifestEntry& e, const io::Session& s) {
    out.sequences.push_back(sequence_from_session(s, angles, e.path));
    // for_each_session guarantees one joint layout; the angles may still be missing in one.
    const EvalSequence &q = out.sequences.back(), &first = out.sequences.front();
    FT_CHECK_INPUT(q.has_angles() == first.has_angles(), e.path, "joint angles differ from the split's first session ",
                   first.name, ": one has /truth or /fused angles, the other none");
  }, vo);
  return out;
}

std::vector<double> load_complete_frames(const std::string& dataset, const std::string& split,
                                         const std::vector<std::string>& marker_names,
                                         int64_t max_frames) {
  const io::Manifest m = io::read_manifest(dataset);
  const int M = int(marker_names.size());
  std::vector<double> rows;
  io::SessionVisitOptions vo;
  vo.read.imu = vo.read.truth = vo.read.fused = vo.read.pred = false;
  check_not_empty(m, split);
  io::for_each_session(m, split, [&](const io::ManifestEntry& e, const io::Session& s) {
    std::vector<int> idx;
    for (const auto& n : marker_names) {
      const auto it = std::find(s.marker_names.begin(), s.marker_names.end(), n);
      FT_CHECK_INPUT(it != s.marker_names.end(), e.path, "has no marker ", n);
      idx.push_back(int(it - s.marker_names.begin()));
    }
    const int SM = s.num_markers();
    for (int64_t t = 0; t < s.num_frames; ++t) {
      bool complete = true;
      for (int i = 0; i < M && complete; ++i)
        complete = s.markers_visible[size_t(t) * SM + idx[i]] != 0;
      if (!complete) continue;
      for (int i = 0; i < M; ++i)
        for (int k = 0; k < 3; ++k)
          rows.push_back(double(s.markers_p_W[(size_t(t) * SM + idx[i]) * 3 + k]));
    }
  }, vo);
  const int64_t n = int64_t(rows.size() / (3 * size_t(M)));
  if (n <= max_frames) return rows;
  std::vector<double> sub;
  sub.reserve(size_t(max_frames) * 3 * M);
  for (int64_t i = 0; i < max_frames; ++i) {
    const int64_t src = int64_t(double(i) * double(n) / double(max_frames));
    sub.insert(sub.end(), rows.begin() + src * 3 * M, rows.begin() + (src + 1) * 3 * M);
  }
  return sub;
}

}  // namespace fingertrack::eval
