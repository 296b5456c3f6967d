#include "fingertrack/eval/report.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/process.h"
#include "fingertrack/core/units.h"

namespace fingertrack::eval {

namespace {

using nlohmann::json;

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json stats_json(const ErrorStats& s) {
  return {{"count", s.count}, {"rmse", num(s.rmse)}, {"mae", num(s.mae)},
          {"median", num(s.median)}, {"p95", num(s.p95)}, {"max", num(s.max)}};
}

std::string fmt(double v, int digits = 2) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string csv_num(double v) {
  if (!std::isfinite(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

json joints_json(const JointErrorAccumulator& acc) {
  const JointErrorBreakdown b = acc.breakdown();
  json j;
  j["overall"] = stats_json(b.overall);
  for (size_t i = 0; i < b.finger_names.size(); ++i)
    j["per_finger"][b.finger_names[i]] = stats_json(b.per_finger[i]);
  for (size_t i = 0; i < b.joint_names.size(); ++i)
    j["per_joint"][b.joint_names[i]] = stats_json(b.per_joint[i]);
  for (size_t i = 0; i < b.dof_names.size(); ++i)
    j["per_dof"][b.dof_names[i]] = stats_json(b.per_dof[i]);
  return j;
}

// A row of the first dataset by its method's name (not a --compare model's rows, whose names
// are the user's).
const MethodResult* find(const EvaluationSummary& s, const std::string& scenario,
                         const std::string& method_prefix) {
  for (const auto& r : s.results)
    if (r.dataset == 0 && r.run < 2 && r.scenario == scenario &&
        r.method.compare(0, method_prefix.size(), method_prefix) == 0)
      return &r;
  return nullptr;
}

// The dataset a result belongs to, as given (the summary's own for hand-made summaries).
const std::string& dataset_of(const EvaluationSummary& s, const MethodResult& r) {
  return size_t(r.dataset) < s.datasets.size() ? s.datasets[size_t(r.dataset)].path : s.dataset;
}

std::string dataset_name(const EvaluationSummary& s, int d) {
  return size_t(d) < s.datasets.size() ? s.datasets[size_t(d)].name : s.dataset;
}

std::string ratio(double a, double b) {
  return std::isfinite(a) && std::isfinite(b) && b > 0 ? fmt(a / b) + "x" : "-";
}

}  // namespace

std::string report_json(const EvaluationSummary& s) {
  json j;
  j["format"] = "fingertrack-evaluation-report";
  j["version"] = 1;
  j["model"] = s.model;
  j["model_kind"] = s.model_source;
  j["dataset"] = s.dataset;
  j["split"] = s.split;
  j["seed"] = s.seed;
  j["tracker_settings"] = s.tracker_settings;
  j["angle_source"] = s.angle_source;
  j["sessions"] = s.sessions;
  j["frames"] = s.frames;
  j["complete_frames"] = s.complete_frames;
  j["scenarios"] = s.scenarios;
  json defs = json::array();
  for (const auto& n : s.scenarios) {
    const occlusion::ScenarioDefinition d = occlusion::define_scenario(occlusion::parse_scenario(n), s.scenario_options);
    defs.push_back({{"name", d.name}, {"hidden", d.hidden}, {"duration", d.duration}, {"process", d.process}});
  }
  j["scenario_definitions"] = defs;
  json datasets = json::array();
  for (const auto& d : s.datasets)
    datasets.push_back({{"path", d.path}, {"name", d.name}, {"role", d.shifted ? "shifted" : "in_distribution"},
                        {"sessions", d.sessions}, {"frames", d.frames}, {"complete_frames", d.complete_frames},
                        {"recorded_gaps", d.recorded_gaps},
                        {"recorded_samples", d.recorded_samples}, {"recorded_shifts", d.recorded_shifts}});
  j["datasets"] = datasets;
  j["seconds"] = s.seconds;
  j["units"] = {{"markers", "cm"}, {"joints", "deg"}, {"time", "s"}};
  j["definitions"] = {
      {"marker_euclidean",
       "RMSE = sqrt(mean over samples of |p_pred - p_true|^2), MAE = mean |p_pred - p_true| "
       "(3D distance per marker sample)"},
      {"marker_per_coordinate",
       "RMSE = sqrt(mean over samples and x,y,z of e_k^2) = euclidean RMSE / sqrt(3), MAE = "
       "mean |e_k|: how the reference's Keras script computed its figure"},
      {"set_occluded", "markers hidden by the scenario only (the honest figure)"},
      {"set_all", "every marker of the scored frames, visible ones included (the reference's "
                  "Keras figure; methods that pass visible markers through score 0 there)"},
      {"set_common", "the hidden samples every method of the dataset and scenario predicted "
                     "(Euclidean): methods compared on one sample set; 'of' = all hidden samples"},
      {"shift", "per scenario and method: the in-distribution dataset, each shifted set, and "
                "the shifted sets pooled (every sample counted once)"},
      {"scored_frames", "complete frames: every marker recorded, so its truth is known ('recorded': "
                        "over every replay, datasets[].recorded_shifts)"},
      {"joint", "per angle, difference wrapped to (-180, 180] deg, pooled over angles and "
                "frames with valid truth; 'occluded_frames' = frames where a marker was hidden"},
      {"time_since_occlusion", "seconds since the hidden run of that marker began"}};
  const PaperFigures p;
  j["paper"] = {{"source", "Pavllo et al., IEEE VR 2018"},
                {"joint_rmse_deg", p.joint_rmse_deg}, {"joint_mae_deg", p.joint_mae_deg},
                {"marker_rmse_cm_temporal_0_3s", p.marker_rmse_cm},
                {"marker_mae_cm_temporal_0_3s", p.marker_mae_cm},
                {"last_known_rmse_cm_temporal_0_3s", p.last_known_rmse_cm},
                {"last_known_mae_cm_temporal_0_3s", p.last_known_mae_cm}};
  json results = json::array();
  for (const auto& r : s.results) {
    json e;
    e["scenario"] = r.scenario;
    e["method"] = r.method;
    e["dataset"] = dataset_of(s, r);
    e["dataset_name"] = dataset_name(s, r.dataset);
    e["model"] = s.model;
    e["seed"] = s.seed;
    e["split"] = s.split;
    e["frames"] = r.frames;
    e["wall_seconds"] = r.wall_seconds;
    if (r.has_markers) {
      json m;
      m["scored_frames"] = r.scored_frames;
      m["frames_with_hidden_markers"] = r.occluded_frames;
      m["unpredicted_hidden"] = r.unpredicted_markers;
      m["unpredicted_visible"] = r.unpredicted_visible;
      m["occluded"] = {{"euclidean", stats_json(r.occluded.euclidean(core::kCmPerM))},
                       {"per_coordinate", stats_json(r.occluded.per_coordinate(core::kCmPerM))}};
      m["all"] = {{"euclidean", stats_json(r.all.euclidean(core::kCmPerM))},
                  {"per_coordinate", stats_json(r.all.per_coordinate(core::kCmPerM))}};
      m["common"] = {{"euclidean", stats_json(r.common.stats(core::kCmPerM))}, {"of", r.common_of}};
      for (size_t i = 0; i < r.per_marker.size(); ++i)
        m["per_marker_occluded_euclidean"][r.marker_names[i]] =
            stats_json(r.per_marker[i].euclidean(core::kCmPerM));
      json bins = json::array();
      for (size_t b = 0; b < r.by_time_since_occlusion.size(); ++b) {
        const ErrorStats st = r.by_time_since_occlusion[b].euclidean(core::kCmPerM);
        const bool last = b + 1 == r.by_time_since_occlusion.size();
        bins.push_back({{"from_s", b * r.tso_bin_s},
                        {"to_s", last ? json(nullptr) : json((b + 1) * r.tso_bin_s)},
                        {"count", st.count}, {"rmse", num(st.rmse)}, {"mae", num(st.mae)}});
      }
      m["time_since_occlusion_euclidean"] = bins;
      e["markers"] = m;
    }
    if (r.joints) {
      json jj;
      jj["unpredicted_frames"] = r.unpredicted_joint_frames;
      jj["all_frames"] = joints_json(*r.joints);
      jj["occluded_frames"] = joints_json(*r.joints_occluded_frames);
      e["joints"] = jj;
    }
    results.push_back(e);
  }
  j["results"] = results;
  json shift = json::array();
  for (const ShiftRow& r : shift_rows(s))
    shift.push_back({{"scenario", r.scenario}, {"method", r.method}, {"quantity", r.quantity}, {"role", r.role},
                     {"data", r.data}, {"count", r.count}, {"rmse", num(r.rmse)}, {"mae", num(r.mae)}});
  j["shift"] = shift;
  j["notes"] = s.notes;
  return j.dump(2) + "\n";
}

std::string markers_csv(const EvaluationSummary& s) {
  std::ostringstream o;
  o << "dataset,model,seed,scenario,method,set,family,count,rmse_cm,mae_cm,median_cm,p95_cm,"
       "max_cm,unpredicted\n";
  for (const auto& r : s.results) {
    if (!r.has_markers) continue;
    auto row = [&](const char* set, const char* family, const ErrorStats& st, int64_t unpred) {
      o << csv_field(dataset_of(s, r)) << ',' << csv_field(s.model) << ',' << s.seed << ','
        << csv_field(r.scenario) << ',' << csv_field(r.method) << ',' << set << ',' << family
        << ',' << st.count << ',' << csv_num(st.rmse) << ',' << csv_num(st.mae) << ','
        << csv_num(st.median) << ',' << csv_num(st.p95) << ',' << csv_num(st.max) << ','
        << unpred << '\n';
    };
    row("occluded", "euclidean", r.occluded.euclidean(core::kCmPerM), r.unpredicted_markers);
    row("occluded", "per_coordinate", r.occluded.per_coordinate(core::kCmPerM), r.unpredicted_markers);
    row("all", "euclidean", r.all.euclidean(core::kCmPerM), r.unpredicted_markers + r.unpredicted_visible);
    row("all", "per_coordinate", r.all.per_coordinate(core::kCmPerM),
        r.unpredicted_markers + r.unpredicted_visible);
    row("common", "euclidean", r.common.stats(core::kCmPerM), r.common_of - r.common.count());
  }
  return o.str();
}

std::string markers_per_marker_csv(const EvaluationSummary& s) {
  std::ostringstream o;
  o << "dataset,model,seed,scenario,method,marker,count,rmse_cm,mae_cm,max_cm\n";
  for (const auto& r : s.results) {
    if (!r.has_markers) continue;
    for (size_t i = 0; i < r.per_marker.size(); ++i) {
      const ErrorStats st = r.per_marker[i].euclidean(core::kCmPerM);
      o << csv_field(dataset_of(s, r)) << ',' << csv_field(s.model) << ',' << s.seed << ','
        << csv_field(r.scenario) << ',' << csv_field(r.method) << ',' << csv_field(r.marker_names[i])
        << ',' << st.count << ',' << csv_num(st.rmse) << ',' << csv_num(st.mae) << ','
        << csv_num(st.max) << '\n';
    }
  }
  return o.str();
}

std::string joints_csv(const EvaluationSummary& s) {
  std::ostringstream o;
  o << "dataset,model,seed,scenario,method,frames,group,name,count,rmse_deg,mae_deg,max_deg\n";
  for (const auto& r : s.results) {
    if (!r.joints) continue;
    for (int pass = 0; pass < 2; ++pass) {
      const JointErrorBreakdown b =
          (pass == 0 ? *r.joints : *r.joints_occluded_frames).breakdown();
      const char* frames = pass == 0 ? "all" : "occluded";
      auto row = [&](const char* group, const std::string& name, const ErrorStats& st) {
        o << csv_field(dataset_of(s, r)) << ',' << csv_field(s.model) << ',' << s.seed << ','
          << csv_field(r.scenario) << ',' << csv_field(r.method) << ',' << frames << ','
          << group << ',' << csv_field(name) << ',' << st.count << ',' << csv_num(st.rmse) << ','
          << csv_num(st.mae) << ',' << csv_num(st.max) << '\n';
      };
      row("overall", "all", b.overall);
      for (size_t i = 0; i < b.finger_names.size(); ++i)
        row("finger", b.finger_names[i], b.per_finger[i]);
      for (size_t i = 0; i < b.joint_names.size(); ++i)
        row("joint", b.joint_names[i], b.per_joint[i]);
      for (size_t i = 0; i < b.dof_names.size(); ++i) row("dof", b.dof_names[i], b.per_dof[i]);
    }
  }
  return o.str();
}

std::string time_since_occlusion_csv(const EvaluationSummary& s) {
  std::ostringstream o;
  o << "dataset,model,seed,scenario,method,from_s,to_s,count,rmse_cm,mae_cm\n";
  for (const auto& r : s.results) {
    if (!r.has_markers) continue;
    for (size_t b = 0; b < r.by_time_since_occlusion.size(); ++b) {
      const ErrorStats st = r.by_time_since_occlusion[b].euclidean(core::kCmPerM);
      const bool last = b + 1 == r.by_time_since_occlusion.size();
      o << csv_field(dataset_of(s, r)) << ',' << csv_field(s.model) << ',' << s.seed << ','
        << csv_field(r.scenario) << ',' << csv_field(r.method) << ',' << csv_num(b * r.tso_bin_s)
        << ',' << (last ? std::string("") : csv_num((b + 1) * r.tso_bin_s)) << ',' << st.count
        << ',' << csv_num(st.rmse) << ',' << csv_num(st.mae) << '\n';
    }
  }
  return o.str();
}

std::string cdf_csv(const EvaluationSummary& s) {
  std::ostringstream o;
  o << "dataset,model,seed,scenario,method,quantity,quantile,value\n";
  auto emit = [&](const MethodResult& r, const char* quantity, std::vector<float> v, double scale) {
    if (v.empty()) return;
    std::sort(v.begin(), v.end());
    for (int q = 0; q <= 100; ++q) {
      const double pos = q / 100.0 * double(v.size() - 1);
      const size_t lo = size_t(pos), hi = std::min(lo + 1, v.size() - 1);
      const double val = (v[lo] * (1.0 - (pos - double(lo))) + v[hi] * (pos - double(lo))) * scale;
      o << csv_field(dataset_of(s, r)) << ',' << csv_field(s.model) << ',' << s.seed << ','
        << csv_field(r.scenario) << ',' << csv_field(r.method) << ',' << quantity << ','
        << csv_num(q / 100.0) << ',' << csv_num(val) << '\n';
    }
  };
  for (const auto& r : s.results) {
    if (r.has_markers) emit(r, "marker_cm", r.occluded.distance_samples(), core::kCmPerM);
    if (r.joints) emit(r, "joint_deg", r.joints->overall().samples(), core::kDegPerRad);
  }
  return o.str();
}

std::vector<ShiftRow> shift_rows(const EvaluationSummary& s) {
  std::vector<ShiftRow> out;
  if (s.datasets.size() < 2) return out;
  for (const std::string& scen : s.scenarios) {
    for (const MethodResult& base : s.results) {
      if (base.dataset != 0 || base.scenario != scen) continue;
      for (const bool markers : {true, false}) {
        if (markers ? !base.has_markers : !base.joints) continue;
        auto stats = [&](const MethodResult& r) {
          return markers ? r.occluded.euclidean(core::kCmPerM) : r.joints->overall().stats(core::kDegPerRad);
        };
        auto row = [&](const char* role, const std::string& data, const ErrorStats& st) {
          out.push_back({scen, base.method, markers ? "hidden_markers_cm" : "joints_deg", role, data, st.count,
                         st.rmse, st.mae});
        };
        row("in_distribution", dataset_name(s, 0), stats(base));
        MarkerErrorAccumulator pooled_markers(false);
        ErrorAccumulator pooled_joints(false);
        bool any = false;
        for (const MethodResult& r : s.results) {
          if (r.dataset == 0 || r.scenario != scen || r.method != base.method) continue;
          if (markers ? !r.has_markers : !r.joints) continue;
          row("shifted", dataset_name(s, r.dataset), stats(r));
          if (markers)
            pooled_markers.merge(r.occluded);
          else
            pooled_joints.merge(r.joints->overall());
          any = true;
        }
        if (any)
          row("shifted_pooled", "shifted, pooled",
              markers ? pooled_markers.euclidean(core::kCmPerM) : pooled_joints.stats(core::kDegPerRad));
      }
    }
  }
  return out;
}

std::string shift_csv(const EvaluationSummary& s) {
  std::ostringstream o;
  o << "model,seed,split,scenario,method,quantity,role,data,count,rmse,mae\n";
  for (const ShiftRow& r : shift_rows(s))
    o << csv_field(s.model) << ',' << s.seed << ',' << s.split << ',' << csv_field(r.scenario) << ','
      << csv_field(r.method) << ',' << r.quantity << ',' << r.role << ',' << csv_field(r.data) << ',' << r.count
      << ',' << csv_num(r.rmse) << ',' << csv_num(r.mae) << '\n';
  return o.str();
}

namespace {

// "## In distribution vs shifted": per scenario a table of each quantity, a row per dataset
// role, a column per method.
void shift_markdown(const EvaluationSummary& s, std::ostringstream& o) {
  const std::vector<ShiftRow> rows = shift_rows(s);
  if (rows.empty()) return;
  o << "## In distribution vs shifted\n\n"
       "Each method on the in-distribution split (`" << dataset_name(s, 0) << "`, split `" << s.split
    << "`) and on every shifted set (test only: never used to train or choose), then pooled over the "
       "shifted sets (every sample counted once), and pooled / in distribution. Hidden markers: 3D RMSE "
       "over the hidden samples, cm; joints: RMSE over every angle of the frames with valid truth, deg.\n\n";
  for (const std::string& scen : s.scenarios) {
    for (const char* quantity : {"hidden_markers_cm", "joints_deg"}) {
      std::vector<std::string> methods;  // those with a figure (none hides no marker)
      for (const ShiftRow& r : rows)
        if (r.scenario == scen && r.quantity == quantity && r.count > 0 &&
            std::find(methods.begin(), methods.end(), r.method) == methods.end())
          methods.push_back(r.method);
      if (methods.empty()) continue;
      const bool markers = std::string(quantity) == "hidden_markers_cm";
      o << "`" << scen << "`, " << (markers ? "hidden markers, 3D RMSE (cm)" : "joints, RMSE (deg)") << ":\n\n| data |";
      for (const auto& m : methods) o << " " << m << " |";
      o << "\n|---|";
      for (size_t i = 0; i < methods.size(); ++i) o << "---|";
      o << "\n";
      auto value = [&](const std::string& role, const std::string& data, const std::string& method) {
        for (const ShiftRow& r : rows)
          if (r.scenario == scen && r.quantity == quantity && r.method == method && r.role == role &&
              (data.empty() || r.data == data))
            return r.rmse;
        return std::numeric_limits<double>::quiet_NaN();
      };
      auto line = [&](const std::string& label, const std::string& role, const std::string& data) {
        o << "| " << label << " |";
        for (const auto& m : methods) o << " " << fmt(value(role, data, m)) << " |";
        o << "\n";
      };
      line("in distribution: " + dataset_name(s, 0), "in_distribution", "");
      for (size_t d = 1; d < s.datasets.size(); ++d)
        line("shifted: " + s.datasets[d].name, "shifted", s.datasets[d].name);
      line("shifted, pooled", "shifted_pooled", "");
      o << "| shifted, pooled / in distribution |";
      for (const auto& m : methods)
        o << " " << ratio(value("shifted_pooled", "", m), value("in_distribution", "", m)) << " |";
      o << "\n\n";
    }
  }
}

// The run: model, data, seed, tracker settings, and the scenarios' table.
void header_markdown(const EvaluationSummary& s, std::ostringstream& o) {
  o << "# Evaluation report\n\n";
  o << "- model: `" << s.model << "` (" << s.model_source << ")\n";
  o << "- dataset: `" << s.dataset << "`, split `" << s.split << "`: " << s.sessions.size()
    << " sessions, " << s.frames << " frames, " << s.complete_frames
    << " complete (scored for markers)\n";
  o << "- joint truth: " << (s.angle_source.empty() ? "none" : s.angle_source) << "; seed "
    << s.seed << "; " << fmt(s.seconds, 1) << " s\n";
  for (size_t d = 1; d < s.datasets.size(); ++d)
    o << "- shifted set: `" << s.datasets[d].path << "` (" << s.datasets[d].name << "): "
      << s.datasets[d].sessions.size() << " sessions, " << s.datasets[d].frames << " frames, "
      << s.datasets[d].complete_frames << " complete\n";
  o << "- model row runs with: " << s.tracker_settings << "\n\n";
  o << "## Scenarios\n\n"
       "Each hides markers on top of the recorded visibility, causally, the same masks for every "
       "method (seed " << s.seed << "); errors are scored on complete frames (every marker recorded, so "
       "its truth is known).\n\n"
    << occlusion::scenario_table_markdown(s.scenarios, s.scenario_options) << "\n";
}

// Our figures beside the paper's (Pavllo et al. 2018), per method.
void paper_markdown(const EvaluationSummary& s, std::ostringstream& o) {
  const PaperFigures p;
  o << "## The paper beside ours\n\n";
  o << "Marker errors in cm, joint errors in degrees. *Occluded, 3D* = Euclidean distance over "
       "the hidden markers only (the honest figure). *All, per coord.* = per-coordinate error "
       "over every marker including the visible ones, the way the reference's Keras script "
       "computed its number. The paper does not say which it reports for the temporal "
       "scenario; both are given.\n\n";
  o << "| figure | paper | ours: model | ours: reference .bin | last known | moving avg | affine "
       "| PCA | markers-only IK |\n|---|---|---|---|---|---|---|---|---|\n";
  auto cell = [&](const std::string& scen, const std::string& method, int which) -> std::string {
    const MethodResult* r = find(s, scen, method);
    if (!r) return "-";
    switch (which) {
      case 0: return r->joints ? fmt(r->joints->breakdown().overall.rmse) : "-";
      case 1: return r->joints ? fmt(r->joints->breakdown().overall.mae) : "-";
      case 2: return r->has_markers ? fmt(r->occluded.euclidean(core::kCmPerM).rmse) : "-";
      case 3: return r->has_markers ? fmt(r->occluded.euclidean(core::kCmPerM).mae) : "-";
      case 4: return r->has_markers ? fmt(r->all.per_coordinate(core::kCmPerM).rmse) : "-";
      case 5: return r->has_markers ? fmt(r->all.per_coordinate(core::kCmPerM).mae) : "-";
      default: return r->has_markers ? fmt(r->common.stats(core::kCmPerM).rmse) : "-";
    }
  };
  const std::vector<std::string> cols = {"model (tracker)", "reference", "last-known",
                                         "moving-average", "affine", "pca", "markers-only-ik"};
  auto table_row = [&](const std::string& label, const std::string& paper,
                       const std::string& scen, int which) {
    o << "| " << label << " | " << paper;
    for (const auto& c : cols) o << " | " << cell(scen, c, which);
    o << " |\n";
  };
  table_row("joint RMSE, no occlusion (`none`)", fmt(p.joint_rmse_deg), "none", 0);
  table_row("joint MAE, no occlusion (`none`)", fmt(p.joint_mae_deg), "none", 1);
  table_row("joint RMSE, `temporal-0-3s`", "-", "temporal-0-3s", 0);
  table_row("marker RMSE occluded 3D, `temporal-0-3s`",
            fmt(p.marker_rmse_cm) + " (LKP " + fmt(p.last_known_rmse_cm) + ")", "temporal-0-3s", 2);
  table_row("marker MAE occluded 3D, `temporal-0-3s`",
            fmt(p.marker_mae_cm) + " (LKP " + fmt(p.last_known_mae_cm) + ")", "temporal-0-3s", 3);
  table_row("marker RMSE occluded 3D, common samples, `temporal-0-3s`", "-", "temporal-0-3s", 6);
  table_row("marker RMSE all, per coord., `temporal-0-3s`",
            fmt(p.marker_rmse_cm) + " (LKP " + fmt(p.last_known_rmse_cm) + ")", "temporal-0-3s", 4);
  table_row("marker MAE all, per coord., `temporal-0-3s`",
            fmt(p.marker_mae_cm) + " (LKP " + fmt(p.last_known_mae_cm) + ")", "temporal-0-3s", 5);
  o << "\nThe paper's figures come from the authors' real PhaseSpace + glove dataset; ours "
       "from the dataset above. The reference .bin row runs the authors' pretrained networks "
       "through the same runtime Tracker; its joint angles are converted from Unity's "
       "left-handed convention (angles about y and z negated), but its rest pose, skeleton "
       "and thumb axes are those of the authors' Perception Neuron glove, not of this hand "
       "model, so its joint row measures that mismatch as much as the network.\n\n";
}

// One scenario's marker and joint tables (in-distribution data).
void scenario_markdown(const EvaluationSummary& s, const std::string& scen, std::ostringstream& o) {
  o << "## Scenario `" << scen << "`\n\n";
  bool any_markers = false, any_joints = false;
  int64_t common = -1, hidden = 0;
  for (const auto& r : s.results) {
    if (r.scenario != scen || r.dataset != 0) continue;
    any_markers = any_markers || r.has_markers;
    any_joints = any_joints || bool(r.joints);
    if (r.has_markers && common < 0) {
      common = r.common.count();
      hidden = r.common_of;
    }
  }
  if (any_markers) {
    if (hidden > 0)
      o << "Common sample set: " << common << " of the " << hidden << " hidden samples ("
        << fmt(100.0 * double(common) / double(hidden), 1)
        << " %), those every method below predicted; the *common* columns score each method on "
           "them, so methods that leave samples unpredicted compare on equal terms.\n\n";
    o << "| method | hidden samples | occluded 3D RMSE | MAE | p95 | max | all per-coord. RMSE | "
         "MAE | unpredicted | common: RMSE | MAE |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& r : s.results) {
      if (r.scenario != scen || !r.has_markers || r.dataset != 0) continue;
      const ErrorStats oe = r.occluded.euclidean(core::kCmPerM), ac = r.all.per_coordinate(core::kCmPerM);
      const ErrorStats cs = r.common.stats(core::kCmPerM);
      o << "| " << r.method << " | " << oe.count << " | " << fmt(oe.rmse) << " | " << fmt(oe.mae)
        << " | " << fmt(oe.p95) << " | " << fmt(oe.max) << " | " << fmt(ac.rmse, 3) << " | "
        << fmt(ac.mae, 3) << " | " << r.unpredicted_markers << " | " << fmt(cs.rmse) << " | "
        << fmt(cs.mae) << " |\n";
    }
    o << "\n";
  }
  if (any_joints) {
    o << "| method | frames | joint RMSE | MAE | max | on frames with hidden markers: RMSE | "
         "MAE | unpredicted frames |\n|---|---|---|---|---|---|---|---|\n";
    for (const auto& r : s.results) {
      if (r.scenario != scen || !r.joints || r.dataset != 0) continue;
      const ErrorStats a = r.joints->breakdown().overall;
      const ErrorStats b = r.joints_occluded_frames->breakdown().overall;
      o << "| " << r.method << " | " << a.count / std::max(1, r.joints->num_dofs()) << " | "
        << fmt(a.rmse) << " | " << fmt(a.mae) << " | " << fmt(a.max) << " | " << fmt(b.rmse)
        << " | " << fmt(b.mae) << " | " << r.unpredicted_joint_frames << " |\n";
    }
    o << "\n";
  }
}

void definitions_markdown(std::ostringstream& o) {
  o << "## Definitions\n\n"
       "- Scored frames are complete frames (all markers recorded); a scenario hides markers on "
       "top of the recorded visibility, causally, in time order.\n"
       "- Marker 3D RMSE = sqrt(mean |e|^2) over hidden samples; per-coordinate RMSE = "
       "sqrt(mean e_k^2) over samples and x,y,z = 3D RMSE / sqrt(3).\n"
       "- Joint errors: per angle, wrapped to (-180, 180], pooled over angles and frames.\n"
       "- Joint truth: `truth` is the simulator's angles; `fused` the angles `fuse` (or `dataset "
       "build`) solved, from the markers and the glove, or from the markers alone when the sessions "
       "have no glove: then a markers-only fit with the subject's calibration, an estimate rather than "
       "a measurement of the angles.\n"
       "- Unpredicted: hidden samples a method could not fill (no history yet); not scored. The "
       "common sample set holds the hidden samples every method predicted.\n\n";
}

}  // namespace

std::string report_markdown(const EvaluationSummary& s, const std::vector<std::string>& figures) {
  std::ostringstream o;
  header_markdown(s, o);
  paper_markdown(s, o);
  for (const auto& scen : s.scenarios) scenario_markdown(s, scen, o);
  shift_markdown(s, o);
  if (!figures.empty()) {
    o << "## Figures\n\n";
    for (const auto& f : figures) o << "![" << f << "](figures/" << f << ")\n\n";
  }
  definitions_markdown(o);
  if (!s.notes.empty()) {
    o << "## Notes\n\n";
    for (const auto& n : s.notes) o << "- " << n << "\n";
  }
  return o.str();
}

void write_report(EvaluationSummary* s, const std::string& out_dir, bool figures,
                  const std::string& python, const std::string& plot_script) {
  namespace fs = std::filesystem;
  auto put = [&](const std::string& name, const std::string& text) {
    core::write_text_file_atomic((fs::path(out_dir) / name).string(), text);
    s->files.push_back(name);
  };
  put("markers.csv", markers_csv(*s));
  put("markers_per_marker.csv", markers_per_marker_csv(*s));
  put("joints.csv", joints_csv(*s));
  put("time_since_occlusion.csv", time_since_occlusion_csv(*s));
  put("cdf.csv", cdf_csv(*s));
  if (s->datasets.size() > 1) put("shift.csv", shift_csv(*s));
  std::vector<std::string> pngs;
  if (figures) {
    core::PlotRun plot = core::run_plot_script(python, plot_script, {out_dir}, (fs::path(out_dir) / "figures").string());
    if (!plot.ok) {
      core::log_warn("evaluate: figures not drawn: ", plot.problem);
      s->notes.push_back("figures not drawn: " + plot.problem);
    }
    pngs = std::move(plot.figures);
    for (const auto& f : pngs) s->files.push_back("figures/" + f);
  }
  s->files.push_back("report.json");
  s->files.push_back("report.md");
  core::write_text_file_atomic((fs::path(out_dir) / "report.json").string(), report_json(*s));
  core::write_text_file_atomic((fs::path(out_dir) / "report.md").string(), report_markdown(*s, pngs));
}

}  // namespace fingertrack::eval
