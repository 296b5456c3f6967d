#include "fingertrack/dataset/card.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "fingertrack/core/data_files.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/process.h"
#include "fingertrack/core/units.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/session.h"
#include "fingertrack/io/session_stats.h"
#include "fingertrack/view/dataset_view.h"

namespace fingertrack::dataset {

namespace fs = std::filesystem;

namespace {

struct Accum {
  SplitCard card;
  std::set<std::string> subjects;
  std::vector<int64_t> missing;                 // per marker
  std::vector<std::vector<double>> gaps;        // per marker, seconds
  std::vector<std::vector<double>> angles;      // per DoF, radians
  std::vector<double> lo, hi;
  std::set<std::string> sources;
};

}  // namespace

DatasetCard compute_card(const io::Manifest& manifest) {
  io::check_manifest_sessions(manifest);
  DatasetCard card;
  card.name = manifest.name;
  std::map<std::string, Accum> acc;
  io::SessionReadOptions ro;
  ro.imu = false;
  ro.pred = false;
  for (const io::ManifestEntry& e : manifest.sessions) {
    const io::Session s = io::read_entry_session(e, ro);
    Accum& a = acc[e.split];
    a.card.split = e.split;
    const int M = s.num_markers();
    if (a.missing.empty()) {
      a.missing.assign(size_t(M), 0);
      a.gaps.assign(size_t(M), {});
      a.card.hidden_at_once.assign(size_t(M + 1), 0);
      for (const std::string& n : s.marker_names) a.card.markers.push_back(MarkerOcclusion{n, 0, 0, 0, 0, 0});
    }
    a.card.sessions += 1;
    a.card.frames += s.num_frames;
    a.card.duration_s += s.num_frames / s.fps;
    a.subjects.insert(s.subject);
    const io::OcclusionStats st = io::compute_occlusion_stats(s);
    for (int m = 0; m < M; ++m) a.missing[size_t(m)] += st.markers[size_t(m)].missing_frames;
    for (size_t i = 0; i < st.events.size(); ++i) a.gaps[size_t(st.events[i].marker)].push_back(st.event_durations_s[i]);
    for (size_t k = 0; k < st.occluded_at_once.size() && k < a.card.hidden_at_once.size(); ++k)
      a.card.hidden_at_once[k] += st.occluded_at_once[k];
    // Angles: the fused ones where valid, else the truth.
    const int J = s.num_joints();
    if (J == 0 || (!s.has_fused() && !s.has_truth())) {
      a.sources.insert("none");
      continue;
    }
    if (a.angles.empty()) {
      a.angles.assign(size_t(J), {});
      const hand::HandModel model = hand::HandModel::parse(s.hand_model, e.path + " (attribute hand_model)");
      const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits();
      for (int j = 0; j < J; ++j) {
        a.lo.push_back(j < lo.size() ? lo[j] : -core::kPi);
        a.hi.push_back(j < hi.size() ? hi[j] : core::kPi);
        DofCoverage d;
        d.name = s.joint_names[size_t(j)];
        d.limit_lo_deg = a.lo.back() * core::kDegPerRad;
        d.limit_hi_deg = a.hi.back() * core::kDegPerRad;
        a.card.dofs.push_back(d);
      }
    }
    const bool fused = s.has_fused();
    a.sources.insert(fused ? "fused" : "truth");
    const std::vector<float>& ang = fused ? s.fused_angles : s.truth_angles;
    for (int64_t t = 0; t < s.num_frames; ++t) {
      if (fused && !s.fused_valid[size_t(t)]) continue;
      ++a.card.angle_frames;
      for (int j = 0; j < J && j < int(a.angles.size()); ++j) a.angles[size_t(j)].push_back(ang[size_t(t) * size_t(J) + size_t(j)]);
    }
  }
  for (const char* split : {"train", "val", "test"}) {
    auto it = acc.find(split);
    if (it == acc.end()) continue;
    Accum& a = it->second;
    SplitCard& c = a.card;
    c.subjects.assign(a.subjects.begin(), a.subjects.end());
    int64_t missing = 0;
    for (size_t m = 0; m < c.markers.size(); ++m) {
      MarkerOcclusion& o = c.markers[m];
      missing += a.missing[m];
      o.missing_percent = c.frames ? 100.0 * double(a.missing[m]) / double(c.frames) : 0.0;
      o.gaps = int64_t(a.gaps[m].size());
      o.gap_p50_s = io::percentile(a.gaps[m], 50);
      o.gap_p90_s = io::percentile(a.gaps[m], 90);
      o.gap_max_s = a.gaps[m].empty() ? 0.0 : *std::max_element(a.gaps[m].begin(), a.gaps[m].end());
    }
    c.missing_percent = c.frames && !c.markers.empty() ? 100.0 * double(missing) / double(c.frames * int64_t(c.markers.size())) : 0.0;
    c.angle_source = a.sources.empty() ? "none" : a.sources.size() == 1 ? *a.sources.begin() : "mixed";
    for (size_t j = 0; j < c.dofs.size(); ++j) {
      DofCoverage& d = c.dofs[j];
      std::vector<double>& v = a.angles[j];
      if (v.empty()) continue;
      d.min_deg = *std::min_element(v.begin(), v.end()) * core::kDegPerRad;
      d.max_deg = *std::max_element(v.begin(), v.end()) * core::kDegPerRad;
      d.p5_deg = io::percentile(v, 5) * core::kDegPerRad;
      d.p50_deg = io::percentile(v, 50) * core::kDegPerRad;
      d.p95_deg = io::percentile(v, 95) * core::kDegPerRad;
      std::vector<bool> hit(kCoverageBins, false);
      const double range = a.hi[j] - a.lo[j];
      if (range > 0) {
        for (double x : v) {
          const int b = int(std::floor((x - a.lo[j]) / range * kCoverageBins));
          if (b >= 0 && b < kCoverageBins) hit[size_t(b)] = true;
          else if (b == kCoverageBins) hit.back() = true;  // on the upper limit
        }
      }
      d.coverage = double(std::count(hit.begin(), hit.end(), true)) / kCoverageBins;
    }
    card.splits.push_back(std::move(c));
  }
  return card;
}

std::string DatasetCard::to_json() const {
  nlohmann::json j;
  j["name"] = name;
  j["coverage_bins"] = kCoverageBins;
  j["splits"] = nlohmann::json::array();
  for (const SplitCard& c : splits) {
    nlohmann::json s;
    s["split"] = c.split;
    s["sessions"] = c.sessions;
    s["frames"] = c.frames;
    s["duration_s"] = c.duration_s;
    s["subjects"] = c.subjects;
    s["missing_percent"] = c.missing_percent;
    s["hidden_at_once"] = c.hidden_at_once;
    s["angle_source"] = c.angle_source;
    s["angle_frames"] = c.angle_frames;
    s["markers"] = nlohmann::json::array();
    for (const MarkerOcclusion& m : c.markers)
      s["markers"].push_back({{"name", m.name}, {"missing_percent", m.missing_percent}, {"gaps", m.gaps},
                              {"gap_p50_s", m.gap_p50_s}, {"gap_p90_s", m.gap_p90_s}, {"gap_max_s", m.gap_max_s}});
    s["dofs"] = nlohmann::json::array();
    for (const DofCoverage& d : c.dofs)
      s["dofs"].push_back({{"name", d.name}, {"limit_lo_deg", d.limit_lo_deg}, {"limit_hi_deg", d.limit_hi_deg},
                           {"min_deg", d.min_deg}, {"p5_deg", d.p5_deg}, {"p50_deg", d.p50_deg}, {"p95_deg", d.p95_deg},
                           {"max_deg", d.max_deg}, {"coverage", d.coverage}});
    j["splits"].push_back(s);
  }
  return j.dump(2) + "\n";
}

std::string DatasetCard::to_markdown(const std::vector<std::string>& figures) const {
  std::ostringstream o;
  char buf[512];
  o << "# Dataset card: " << name << "\n\n";
  o << "| split | sessions | frames | duration | subjects | markers missing |\n|---|---|---|---|---|---|\n";
  for (const SplitCard& c : splits) {
    std::string subj;
    for (const std::string& s : c.subjects) subj += (subj.empty() ? "" : ", ") + s;
    std::snprintf(buf, sizeof buf, "| %s | %d | %lld | %.1f s | %s | %.2f %% |\n", c.split.c_str(), c.sessions,
                  (long long)c.frames, c.duration_s, subj.c_str(), c.missing_percent);
    o << buf;
  }
  for (const SplitCard& c : splits) {
    o << "\n## " << c.split << "\n\n### Occlusion per marker\n\n";
    o << "| marker | missing | gaps | gap p50 | gap p90 | gap max |\n|---|---|---|---|---|---|\n";
    for (const MarkerOcclusion& m : c.markers) {
      std::snprintf(buf, sizeof buf, "| %s | %.2f %% | %lld | %.3f s | %.3f s | %.3f s |\n", m.name.c_str(), m.missing_percent,
                    (long long)m.gaps, m.gap_p50_s, m.gap_p90_s, m.gap_max_s);
      o << buf;
    }
    o << "\nMarkers hidden at once (frames): ";
    for (size_t k = 0; k < c.hidden_at_once.size(); ++k) o << (k ? ", " : "") << k << ": " << c.hidden_at_once[k];
    o << "\n\n### Angle coverage per DoF (" << c.angle_source << " angles, " << c.angle_frames << " frames)\n\n";
    if (c.dofs.empty()) {
      o << "No angles.\n";
      continue;
    }
    o << "| DoF | limits | min | p5 | p50 | p95 | max | coverage |\n|---|---|---|---|---|---|---|---|\n";
    for (const DofCoverage& d : c.dofs) {
      std::snprintf(buf, sizeof buf, "| %s | %.0f..%.0f° | %.1f° | %.1f° | %.1f° | %.1f° | %.1f° | %.0f %% |\n", d.name.c_str(),
                    d.limit_lo_deg, d.limit_hi_deg, d.min_deg, d.p5_deg, d.p50_deg, d.p95_deg, d.max_deg, 100.0 * d.coverage);
      o << buf;
    }
  }
  o << "\nCoverage: share of the " << kCoverageBins << " equal bins of each DoF's limit range that hold a frame.\n";
  if (!figures.empty()) {
    o << "\n## Figures\n\n";
    for (const std::string& f : figures) o << "![" << f << "](" << f << ")\n";
  }
  return o.str();
}

CardFiles write_card(const std::string& dir, const DatasetCard& card, const CardOptions& options) {
  CardFiles out;
  core::write_text_file_atomic((fs::path(dir) / "card.json").string(), card.to_json());
  out.files.push_back("card.json");
  std::vector<std::string> figures;
  if (options.figures) {
    const std::string script = options.plot_script.empty() ? core::data_file("scripts/plot_dataset.py") : options.plot_script;
    const core::PlotRun plot = core::run_plot_script(options.python, script, {dir}, (fs::path(dir) / "figures").string());
    if (!plot.ok) out.note = "figures not drawn: " + plot.problem;
    for (const std::string& f : plot.figures) figures.push_back("figures/" + f);
    if (!out.note.empty()) core::log_warn("dataset card: ", out.note);
  }
  std::string md = card.to_markdown(figures), view_note;
  if (options.view && view::write_dataset_view(dir, &view_note)) {
    md += "\n## See a sample\n\n[view.html](view.html): 20 s of each split in 3D (markers, skeletons, visibility):";
    for (const SplitCard& c : card.splits) md += " [" + c.split + "](view.html#" + c.split + ")";
    md += "\n";
    out.files.push_back("view.html");
  } else if (options.view) {
    out.note += (out.note.empty() ? "" : "; ") + view_note;
    core::log_warn("dataset card: ", view_note);
  }
  core::write_text_file_atomic((fs::path(dir) / "card.md").string(), md);
  out.files.push_back("card.md");
  out.files.insert(out.files.end(), figures.begin(), figures.end());
  return out;
}

CardFiles make_card(const std::string& dir, const CardOptions& options) {
  return write_card(dir, compute_card(io::read_manifest(dir)), options);
}

}  // namespace fingertrack::dataset
