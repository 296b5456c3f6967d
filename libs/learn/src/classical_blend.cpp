#include "fingertrack/learn/classical_blend.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <toml++/toml.h>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/toml_reader.h"
#include "fingertrack/occlusion/scenario.h"

namespace fingertrack::learn {

namespace {

// Per cell (and marker) the sums of the least-squares weight: error(g) = r - g d with d the
// network's estimate minus the affine combination and r the truth minus what alpha = 0
// reports.
struct Sums {
  double dd = 0.0, dr = 0.0, rr = 0.0;
  int64_t n = 0;
  // Sums of squared errors of the affine combination (alpha 0) and of the network (alpha 1).
  double affine() const { return rr; }
  double network() const { return rr - 2.0 * dr + dd; }
};

double clamp01(double x) { return std::isfinite(x) ? std::clamp(x, 0.0, 1.0) : 0.0; }

// One scenario's samples: d and r per hidden known sample, with its marker and cell.
struct Sample {
  int marker = 0, cell = 0;
  float d[3], r[3];
};

}  // namespace

std::string BlendCalibrationSummary::report() const {
  std::ostringstream os;
  char buf[256];
  os << "classical blend fitted on the val split (in-sample, hidden-marker RMSE): ";
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    if (r.samples == 0)  // no RMSE to give (not 0 cm)
      std::snprintf(buf, sizeof buf, "%s%s no samples", i ? "; " : "", r.scenario.c_str());
    else
      std::snprintf(buf, sizeof buf, "%s%s %lld samples: network %.3f cm, affine %.3f, blend %.3f",
                    i ? "; " : "", r.scenario.c_str(), static_cast<long long>(r.samples),
                    100.0 * r.network_m, 100.0 * r.classical_m, 100.0 * r.blend_m);
    os << buf;
  }
  std::snprintf(buf, sizeof buf, " (%d of %d cells fitted on their own samples, the rest on coarser cells or 0)",
                cells_used, cells);
  os << buf;
  return os.str();
}

namespace {

// The samples of every scenario: the tracker (alpha 0 everywhere) over each val run under the
// scenario's masks.
std::vector<std::vector<Sample>> collect_samples(runtime::Tracker& tracker, const runtime::ModelBundle& bundle,
                                                 const SequenceSplit& val,
                                                 const BlendCalibrationOptions& options,
                                                 BlendCalibrationSummary* sum) {
  const int M = bundle.num_markers();
  occlusion::ScenarioOptions sopt;
  sopt.seed = options.seed;
  std::vector<std::vector<Sample>> per_scenario(options.scenarios.size());
  std::vector<uint8_t> vis(static_cast<size_t>(M));
  for (size_t si = 0; si < options.scenarios.size(); ++si) {
    const occlusion::ScenarioSpec spec = occlusion::parse_scenario(options.scenarios[si], "marker.blend.scenarios");
    for (size_t run = 0; run < val.run_begin.size(); ++run) {
      const int64_t t0 = val.run_begin[run], T = val.run_end[run] - t0;
      if (T < 2) continue;
      occlusion::MaskContext c;
      c.num_frames = T;
      c.num_markers = M;
      c.time = val.time.data() + t0;
      c.recorded_visible = val.seen.data() + size_t(t0) * size_t(M);
      c.stream_id = run;
      if (!bundle.marker_options.align_on_all_visible) {
        c.alignment_capable.assign(size_t(M), 0);
        for (int a : bundle.alignment_markers) c.alignment_capable[size_t(a)] = 1;
      }
      occlusion::OcclusionMask mask;
      try {
        mask = occlusion::make_occlusion_mask(spec, sopt, c);
      } catch (const core::InputError& e) {
        core::log_warn(std::string("classical blend: scenario ") + spec.name + " skipped on a val run: " + e.what());
        continue;
      }
      tracker.reset();
      for (int64_t t = 0; t < T; ++t) {
        const size_t f = size_t(t0 + t);
        const float* p = val.p_W.data() + f * 3 * size_t(M);
        const uint8_t* seen = val.seen.data() + f * size_t(M);
        for (int m = 0; m < M; ++m) vis[size_t(m)] = seen[m] && !mask.is_occluded(t, m) ? 1 : 0;
        const runtime::TrackerFrame& out = tracker.update(val.time[f], p, vis.data(), M);
        ++sum->frames;
        if (out.status != runtime::TrackStatus::kTracked) continue;
        const runtime::Tracker::BlendInputs& in = tracker.blend_inputs();
        for (int m = 0; m < M; ++m) {
          const int cell = in.cell[size_t(m)];
          if (cell < 0 || !seen[m] || !mask.is_occluded(t, m)) continue;
          Sample smp;
          smp.marker = m;
          smp.cell = cell;
          for (int k = 0; k < 3; ++k) {
            const size_t i = size_t(3 * m + k);
            smp.d[k] = in.network_W[i] - in.classical_W[i];
            smp.r[k] = p[i] - out.p_W[i];
          }
          per_scenario[si].push_back(smp);
        }
      }
    }
  }
  return per_scenario;
}

// alpha per marker and cell from the samples' sums (see the header and the comments below).
void fit_alpha(const std::vector<std::vector<Sample>>& per_scenario, const BlendCalibrationOptions& options,
               int M, runtime::ClassicalBlend* blend, BlendCalibrationSummary* sum) {
  const runtime::ClassicalBlend& edges = *blend;
  const int C = edges.bins();
  std::vector<Sums> pooled(static_cast<size_t>(C)), own(static_cast<size_t>(M) * static_cast<size_t>(C));
  for (const auto& samples : per_scenario)
    for (const Sample& s : samples) {
      for (Sums* x : {&pooled[size_t(s.cell)], &own[size_t(s.marker) * size_t(C) + size_t(s.cell)]}) {
        for (int k = 0; k < 3; ++k) {
          x->dd += double(s.d[k]) * s.d[k];
          x->dr += double(s.d[k]) * s.r[k];
          x->rr += double(s.r[k]) * s.r[k];
        }
        ++x->n;
      }
      ++sum->samples;
    }
  FT_CHECK_INPUT(sum->samples > 0, "classical blend",
                 "no hidden val marker with a known position and an affine estimate under ",
                 "marker.blend.scenarios: the val split is too short to fit the blend "
                 "(marker.blend.enabled = false trains without it)");
  // A sparse cell backs off to coarser cells: pooled over the deformation bins (time and
  // disagreement), then over the time bins too (disagreement alone); with none filled, 0.
  const int H = edges.deformation_bins(), D = edges.disagreement_bins();
  auto td = [&](int c) { return (c / (H * D)) * D + c % D; };
  std::vector<Sums> by_td(static_cast<size_t>(edges.time_bins() * D)), by_d(static_cast<size_t>(D));
  for (int c = 0; c < C; ++c)
    for (Sums* x : {&by_td[size_t(td(c))], &by_d[size_t(c % D)]}) {
      x->dd += pooled[size_t(c)].dd;
      x->dr += pooled[size_t(c)].dr;
      x->rr += pooled[size_t(c)].rr;
      x->n += pooled[size_t(c)].n;
    }
  blend->alpha.setZero(M, C);
  sum->cells = C;
  for (int c = 0; c < C; ++c) {
    // A disagreement larger than any seen on val takes the largest seen below it (at the
    // same time and hidden bins first): such gaps are where the affine combination's heavy
    // tail lies, and 0 there would trust the estimate that is most likely the one off.
    const Sums* p = nullptr;
    for (int d = c % D; d >= 0 && !p; --d) {
      const int c2 = c - c % D + d;
      for (const Sums* x : {&pooled[size_t(c2)], &by_td[size_t(td(c2))], &by_d[size_t(d)]})
        if (!p && x->n >= options.min_samples && x->dd > 0.0) p = x;
    }
    if (!p) continue;
    sum->cells_used += p == &pooled[size_t(c)] ? 1 : 0;
    const double a_c = clamp01(p->dr / p->dd);
    const double prior_dd = options.prior_samples * p->dd / double(p->n);
    // Room for unfamiliar motion: with independent errors, a weight g stays no worse than the
    // affine combination (A) while the network's squared error (N) grows up to shift_margin
    // times its val figure when g <= 2 A / (A + shift_margin N). Where the network is only a
    // little better on val this keeps the blend near the affine combination.
    const double cap = clamp01(2.0 * p->affine() / (p->affine() + options.shift_margin * std::max(0.0, p->network())));
    for (int m = 0; m < M; ++m) {
      const Sums& o = own[size_t(m) * size_t(C) + size_t(c)];
      const double den = o.dd + prior_dd;
      const double a = den > 0.0 ? clamp01((o.dr + a_c * prior_dd) / den) : a_c;
      blend->alpha(m, c) = float(std::min(a, cap));
    }
  }
}

// In-sample figures: error of alpha = 1 (network), 0 (affine), fitted; per scenario, then "all".
void in_sample_rows(const std::vector<std::vector<Sample>>& per_scenario, const BlendCalibrationOptions& options,
                    const runtime::ClassicalBlend& blend, BlendCalibrationSummary* sum) {
  BlendCalibrationSummary::Row all;
  all.scenario = "all";
  double se_all[3] = {0, 0, 0};
  for (size_t si = 0; si < per_scenario.size(); ++si) {
    double se[3] = {0, 0, 0};
    for (const Sample& s : per_scenario[si]) {
      const double g[3] = {1.0, 0.0, double(blend.alpha(s.marker, s.cell))};
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) {
          const double e = double(s.r[k]) - g[j] * s.d[k];
          se[j] += e * e;
        }
    }
    BlendCalibrationSummary::Row row;
    row.scenario = options.scenarios[si];
    row.samples = int64_t(per_scenario[si].size());
    const double n = std::max<double>(1.0, double(row.samples));
    row.network_m = std::sqrt(se[0] / n);
    row.classical_m = std::sqrt(se[1] / n);
    row.blend_m = std::sqrt(se[2] / n);
    sum->rows.push_back(row);
    for (int j = 0; j < 3; ++j) se_all[j] += se[j];
    all.samples += row.samples;
  }
  const double n = std::max<double>(1.0, double(all.samples));
  all.network_m = std::sqrt(se_all[0] / n);
  all.classical_m = std::sqrt(se_all[1] / n);
  all.blend_m = std::sqrt(se_all[2] / n);
  sum->rows.push_back(all);
}

}  // namespace

runtime::ClassicalBlend calibrate_classical_blend(const runtime::ModelBundle& bundle, const SequenceSplit& val,
                                         const BlendCalibrationOptions& options,
                                         const runtime::TrackerOptions& tracker_options,
                                         BlendCalibrationSummary* summary) {
  const int M = bundle.num_markers();
  FT_CHECK_INPUT(val.num_markers == M, "classical blend", "the ", val.name, " split has ",
                 val.num_markers, " markers, the model ", M);
  // alpha = 0 everywhere: the tracker reports the affine combination where it has one and
  // exposes the network's estimate beside it (Tracker::blend_inputs); the network's side
  // never depends on alpha, so one pass gives every cell's sums.
  runtime::ModelBundle b = bundle;
  b.classical_blend.alpha.setZero(M, b.classical_blend.bins());
  runtime::TrackerOptions topt = tracker_options;
  topt.use_classical_blend = true;
  runtime::Tracker tracker(std::move(b), topt);
  BlendCalibrationSummary sum;
  const std::vector<std::vector<Sample>> per_scenario = collect_samples(tracker, bundle, val, options, &sum);
  runtime::ClassicalBlend blend = tracker.bundle().classical_blend;  // the bundle's edges
  fit_alpha(per_scenario, options, M, &blend, &sum);
  in_sample_rows(per_scenario, options, blend, &sum);
  if (summary) *summary = sum;
  return blend;
}

void write_classical_blend(const std::string& path, const runtime::ClassicalBlend& blend) {
  toml::table t;
  toml::array edges, deformation, disagreement, alpha;
  for (float e : blend.edges_s) edges.push_back(double(e));
  for (float e : blend.deformation_edges_m) deformation.push_back(double(e));
  for (float e : blend.disagreement_edges_m) disagreement.push_back(double(e));
  for (Eigen::Index m = 0; m < blend.alpha.rows(); ++m) {
    toml::array row;
    for (Eigen::Index c = 0; c < blend.alpha.cols(); ++c) row.push_back(double(blend.alpha(m, c)));
    alpha.push_back(std::move(row));
  }
  t.insert("edges_s", edges);
  t.insert("deformation_edges_m", deformation);
  t.insert("disagreement_edges_m", disagreement);
  t.insert("alpha", alpha);
  std::ostringstream os;
  os << "# The classical blend of this run's marker predictor (model_bundle.h ClassicalBlend):\n"
     << "# alpha[marker][cell], 0 = the affine combination, 1 = the network's estimate.\n"
     << t << "\n";
  core::write_text_file_atomic(path, os.str());
}

runtime::ClassicalBlend read_classical_blend(const std::string& path, int M) {
  const toml::table t = core::parse_toml_file(path);
  core::TomlReader r(t, path, "");
  runtime::ClassicalBlend b;
  auto numbers = [&](const char* key) {
    r.require(key);
    return r.get_doubles(key, {});
  };
  b.edges_s.clear();
  for (double e : numbers("edges_s")) b.edges_s.push_back(float(e));
  b.deformation_edges_m.clear();
  for (double e : numbers("deformation_edges_m")) b.deformation_edges_m.push_back(float(e));
  b.disagreement_edges_m.clear();
  for (double e : numbers("disagreement_edges_m")) b.disagreement_edges_m.push_back(float(e));
  r.require("alpha");
  const toml::array* rows = r.array("alpha");
  if (int(rows->size()) != M) r.fail("alpha", "must hold " + std::to_string(M) + " rows (one per marker)");
  b.alpha.resize(M, b.bins());
  for (int m = 0; m < M; ++m) {
    const toml::array* row = (*rows)[size_t(m)].as_array();
    if (!row || int(row->size()) != b.bins())
      r.fail_at(rows->get(size_t(m)), "alpha", "row " + std::to_string(m) + " must hold " +
                                                   std::to_string(b.bins()) + " values (one per cell)");
    for (int c = 0; c < b.bins(); ++c) b.alpha(m, c) = float(r.element_double(*row->get(size_t(c)), "alpha"));
  }
  b.validate(M, path);
  return b;
}

}  // namespace fingertrack::learn
