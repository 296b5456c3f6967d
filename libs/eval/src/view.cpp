#include "fingertrack/eval/view.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/replay/track_replay.h"

namespace fingertrack::eval {
namespace fs = std::filesystem;
namespace {

using replay::TrackInput;
using replay::TrackOutput;

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[128];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

// The tracker's input for one sequence under a scenario mask, in the bundle's marker order:
// what run_method feeds a method (hidden = NaN and 0; a ghost shows as visible).
TrackInput masked_input(const runtime::ModelBundle& b, const EvalSequence& q, const occlusion::OcclusionMask& mask,
                        const std::vector<int>& from_dataset) {
  TrackInput in;
  in.T = q.num_frames;
  in.M = b.num_markers();
  in.fps = q.fps;
  in.time = q.time;
  in.source = q.name;
  in.p.assign(size_t(in.T) * in.M * 3, kNaNf);
  in.vis.assign(size_t(in.T) * in.M, 0);
  double ghost[3];
  for (int64_t t = 0; t < in.T; ++t)
    for (int m = 0; m < in.M; ++m) {
      const int d = from_dataset[size_t(m)];
      const size_t i = size_t(t) * in.M + m;
      const bool hidden = mask.is_occluded(t, d);
      const double* p = q.frame_p_W(t) + 3 * d;
      if (q.frame_visible(t)[d] && !hidden) {
        in.vis[i] = 1;
        for (int k = 0; k < 3; ++k) in.p[3 * i + k] = float(p[k]);
      } else if (hidden && occlusion::ghost_position(mask, t, d, q.frame_p_W(t), q.frame_visible(t), ghost)) {
        in.vis[i] = 1;
        for (int k = 0; k < 3; ++k) in.p[3 * i + k] = float(ghost[k]);
      }
    }
  return in;
}

struct Window {
  int session = -1;
  int64_t begin = 0, end = 0;
  double sum = -1.0;  // squared errors (m^2 or rad^2) inside
  int64_t count = 0;  // samples inside
  std::shared_ptr<const TrackOutput> out;
};

// The W-frame window with the largest sum of e2 (count: samples per frame).
void best_window(const std::vector<double>& e2, const std::vector<int64_t>& n, int64_t W, int session,
                 const std::shared_ptr<const TrackOutput>& out, Window* best) {
  const int64_t T = int64_t(e2.size());
  W = std::min(W, T);
  double sum = 0;
  int64_t cnt = 0;
  for (int64_t t = 0; t < T; ++t) {
    sum += e2[size_t(t)];
    cnt += n[size_t(t)];
    if (t >= W) {
      sum -= e2[size_t(t - W)];
      cnt -= n[size_t(t - W)];
    }
    if (t >= W - 1 && cnt > 0 && sum > best->sum) {
      *best = {session, t - W + 1, t + 1, sum, cnt, out};
    }
  }
}

std::vector<int> dataset_index(const std::vector<std::string>& model, const std::vector<std::string>& dataset,
                               const std::string& what) {
  std::vector<int> idx;
  for (const std::string& n : model) {
    const auto it = std::find(dataset.begin(), dataset.end(), n);
    idx.push_back(it == dataset.end() ? -1 : int(it - dataset.begin()));
  }
  FT_CHECK_INPUT(what.empty() || std::find(idx.begin(), idx.end(), -1) == idx.end(), what,
                 "the model's markers are not all in the dataset");
  return idx;
}

// The masks of evaluate (evaluate.cpp builds the same MaskContext) for a report re-run.
std::vector<occlusion::OcclusionMask> scenario_masks(const runtime::ModelBundle& b, const std::vector<EvalSequence>& seqs,
                                                     const occlusion::ScenarioSpec& spec,
                                                     const occlusion::ScenarioOptions& sopt) {
  const std::vector<std::string>& names = seqs.front().marker_names;
  std::vector<occlusion::OcclusionMask> out;
  for (size_t i = 0; i < seqs.size(); ++i) {
    occlusion::MaskContext c;
    c.num_frames = seqs[i].num_frames;
    c.num_markers = int(names.size());
    c.time = seqs[i].time.data();
    c.recorded_visible = seqs[i].visible.data();
    c.stream_id = i;
    if (!b.marker_options.align_on_all_visible) {
      c.alignment_capable.assign(names.size(), 0);
      for (int a : b.alignment_markers) {
        const auto it = std::find(names.begin(), names.end(), b.marker_names[size_t(a)]);
        if (it != names.end()) c.alignment_capable[size_t(it - names.begin())] = 1;
      }
    }
    out.push_back(occlusion::make_occlusion_mask(spec, sopt, c));
  }
  return out;
}

WorstWindows report_clips(const std::string& dir, const ViewOptions& o, std::vector<std::string>* notes) {
  const std::string path = (fs::path(dir) / "report.json").string();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(core::read_text_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw core::InputError(path, std::string("not a readable report (") + e.what() + ")");
  }
  FT_CHECK_INPUT(j.is_object() && j.value("format", "") == "fingertrack-evaluation-report", path,
                 "not an evaluate report (format is not fingertrack-evaluation-report)");
  std::string model, dataset, split, angle_source, settings;
  uint64_t seed = 1;
  std::vector<std::string> scenarios;
  try {
    model = j.at("model").get<std::string>();
    dataset = j.at("dataset").get<std::string>();
    split = j.at("split").get<std::string>();
    seed = j.at("seed").get<uint64_t>();
    scenarios = j.at("scenarios").get<std::vector<std::string>>();
    angle_source = j.value("angle_source", "");
    settings = j.value("tracker_settings", "");
  } catch (const nlohmann::json::exception& e) {
    throw core::InputError(path, std::string("field missing or of the wrong type: ") + e.what());
  }
  FT_CHECK_INPUT(core::path_exists(dataset), path, "its dataset ", dataset,
                 " is not there (the report's paths are as evaluate was given them: run from the same folder)");
  FT_CHECK_INPUT(core::path_exists(model), path, "its model ", model, " is not there");
  if (!o.scenarios.empty()) scenarios = o.scenarios;
  const AngleSource angles = angle_source == "truth" ? AngleSource::kTruth
                             : angle_source == "fused" ? AngleSource::kFused : AngleSource::kAuto;
  const LoadedSplit data = load_split(dataset, split, angles);
  const runtime::ModelBundle bundle = load_any_model(model, o.load_model, data.sequences.front().hand_model_text, nullptr, notes);
  occlusion::ScenarioOptions sopt = o.scenario;
  sopt.seed = seed;
  std::vector<std::vector<occlusion::OcclusionMask>> masks;
  for (const std::string& s : scenarios) masks.push_back(scenario_masks(bundle, data.sequences, occlusion::parse_scenario(s), sopt));
  notes->push_back(dir + ": the report's model re-run on " + dataset + " (split " + split + ", seed " + std::to_string(seed) +
                   ") with " + describe(o.tracker));
  if (!settings.empty() && settings != describe(o.tracker))
    notes->push_back("the report ran with other tracker settings (" + settings + "): pass the same options to match it");
  return worst_window_clips(bundle, o.tracker, data, split, scenarios, masks, o.windows, notes);
}

std::string mb(int64_t bytes) { return fmt("%.1f MB", double(bytes) / 1e6); }

}  // namespace

void WorstWindowOptions::validate() const {
  FT_CHECK_INPUT(window_s >= 0.1 && window_s <= 600.0, "view options", "window_s = ", window_s, ": must be in [0.1, 600]");
}

WorstWindows worst_window_clips(const runtime::ModelBundle& bundle, const runtime::TrackerOptions& tracker, const LoadedSplit& split,
                                const std::string& split_name, const std::vector<std::string>& scenario_names,
                                const std::vector<std::vector<occlusion::OcclusionMask>>& masks,
                                const WorstWindowOptions& options, std::vector<std::string>* notes) {
  options.validate();
  FT_ASSERT(scenario_names.size() == masks.size(), "one mask set per scenario");
  const std::vector<EvalSequence>& seqs = split.sequences;
  FT_ASSERT(!seqs.empty(), "an empty split");
  const io::Manifest manifest = io::read_manifest(split.manifest_path);
  const std::vector<const io::ManifestEntry*> entries = manifest.split(split_name);
  FT_ASSERT(entries.size() == seqs.size(), "the split's manifest entries changed");
  const EvalSequence& first = seqs.front();
  const std::vector<int> from_dataset = dataset_index(bundle.marker_names, first.marker_names, first.name);
  const int M = bundle.num_markers(), J = bundle.num_joints();
  // Dataset joint j <-> bundle joint.
  std::vector<std::pair<int, int>> joints;
  for (int j = 0; j < first.num_joints(); ++j)
    for (int k = 0; k < J; ++k)
      if (bundle.joint_names[size_t(k)] == first.joint_names[size_t(j)]) joints.push_back({j, k});
  const bool score_joints = bundle.has_joints() && first.has_angles() && !joints.empty();

  WorstWindows out;
  double best_rms = -1.0;
  runtime::Tracker tr(bundle, tracker);
  for (size_t si = 0; si < scenario_names.size(); ++si) {
    const std::string& sc = scenario_names[si];
    // Fewer: skipped on this split (evaluate says why); more: replays of `recorded`, the
    // first one shown.
    if (masks[si].size() < seqs.size()) {
      notes->push_back(sc + ": no masks: no window");
      continue;
    }
    Window wm, wj;
    for (size_t i = 0; i < seqs.size(); ++i) {
      const EvalSequence& q = seqs[i];
      const int64_t T = q.num_frames;
      const TrackInput in = masked_input(bundle, q, masks[si][i], from_dataset);
      tr.reset();
      auto res = std::make_shared<const TrackOutput>(replay::replay(tr, in, false));
      std::vector<double> em(size_t(T), 0.0), ej(size_t(T), 0.0);
      std::vector<int64_t> nm(size_t(T), 0), nj(size_t(T), 0);
      for (int64_t t = 0; t < T; ++t) {
        for (int m = 0; m < M; ++m) {
          const int d = from_dataset[size_t(m)];
          if (!masks[si][i].is_occluded(t, d) || !q.frame_visible(t)[d]) continue;
          double e = 0;
          for (int k = 0; k < 3; ++k) e += std::pow(double(res->p_W[(size_t(t) * M + m) * 3 + k]) - q.frame_p_W(t)[3 * d + k], 2);
          if (!std::isfinite(e)) continue;
          em[size_t(t)] += e;
          ++nm[size_t(t)];
        }
        if (score_joints && q.angles_valid[size_t(t)] && res->status[size_t(t)] != uint8_t(runtime::TrackStatus::kNoPose))
          for (const auto& [dj, bj] : joints) {
            const double e = core::wrap_angle(double(res->angles[size_t(t) * J + bj]) - q.angles[size_t(t) * q.num_joints() + dj]);
            if (!std::isfinite(e)) continue;
            ej[size_t(t)] += e * e;
            ++nj[size_t(t)];
          }
      }
      const int64_t W = std::max<int64_t>(2, int64_t(std::llround(options.window_s * q.fps)));
      best_window(em, nm, W, int(i), res, &wm);
      if (score_joints) best_window(ej, nj, W, int(i), res, &wj);
    }
    if (wm.session < 0) notes->push_back(sc + ": the scenario hid no recorded marker: no marker window");
    if (!score_joints && si == 0)
      notes->push_back(bundle.has_joints() ? "the split has no angles to score: no joint windows"
                                           : "the model is marker-only: no joint windows");
    for (int kind = 0; kind < 2; ++kind) {
      const Window& w = kind == 0 ? wm : wj;
      if (w.session < 0) continue;
      const EvalSequence& q = seqs[size_t(w.session)];
      const io::Session base = io::read_entry_session(*entries[size_t(w.session)]);
      FT_ASSERT(base.num_frames == q.num_frames, "session ", q.name, " changed since it was loaded");
      TrackInput in = masked_input(bundle, q, masks[si][size_t(w.session)], from_dataset);
      in.session = base;
      in.session.markers_p_W.clear();
      in.session.markers_visible.clear();
      in.from_session = true;
      const io::Session pred = replay::prediction_session(bundle, in, *w.out, "fingertrack evaluate --view");
      view::ClipOptions co;
      co.start_s = q.time[size_t(w.begin)];
      if (w.end < q.num_frames) co.end_s = q.time[size_t(w.end)];
      view::ViewClip c = view::clip_from_session(base, &pred, q.name, co);
      const double rms = std::sqrt(w.sum / double(w.count));
      const std::string what = kind == 0 ? "markers" : "joints";
      c.name = sc + ": worst " + what + " (" + q.name + fmt(", %.1f-%.1f s)", co.start_s, q.time[size_t(w.end - 1)]);
      c.anchor = sc + "/" + what;
      c.description = kind == 0 ? fmt("hidden-marker RMSE %.2f cm over %.0f hidden samples", rms * core::kCmPerM, double(w.count))
                                : fmt("joint RMSE %.2f deg over %.0f angles", rms * core::kDegPerRad, double(w.count));
      c.description += ": the " + fmt("%.1f s", options.window_s) + " window of the " + split_name + " split with the largest " +
                       (kind == 0 ? "sum of squared hidden-marker errors" : "sum of squared joint errors");
      if (kind == 0)
        for (size_t k = 0; k < c.series.size(); ++k)
          if (c.series[k].source == "markers") c.default_series = int(k);
      // Opens on the frame where the plotted error peaks.
      if (c.default_series >= 0) {
        const std::vector<float>& v = c.series[size_t(c.default_series)].values;
        for (size_t k = 0; k < v.size(); ++k)
          if (v[k] > v[size_t(c.first_frame)] || std::isnan(v[size_t(c.first_frame)])) c.first_frame = int64_t(k);
      }
      // The page opens on the marker window with the largest RMSE.
      if (kind == 0 && rms > best_rms) {
        best_rms = rms;
        out.first = int(out.clips.size());
      }
      out.clips.push_back(std::move(c));
    }
  }
  if (out.first < 0) out.first = 0;
  return out;
}

void write_evaluation_view(const EvaluateOptions& opt, const runtime::ModelBundle& bundle, const LoadedSplit& split,
                           const std::vector<std::vector<occlusion::OcclusionMask>>& masks, EvaluationSummary* sum) {
  view::ViewPage page;
  page.title = "evaluate: " + opt.model + " on " + opt.dataset + " (" + opt.split + ")";
  page.created_by = "fingertrack evaluate --view";
  try {
    view::check_page_assets();
    WorstWindows w = worst_window_clips(bundle, opt.tracker, split, opt.split, sum->scenarios, masks, {}, &page.notes);
    page.clips = std::move(w.clips);
    page.first_clip = w.first;
    if (page.clips.empty()) {
      sum->notes.insert(sum->notes.begin(), "view.html not written: no scenario hid a marker or had joint errors");
      return;
    }
    const view::PageSummary ps = view::write_page((fs::path(opt.out_dir) / "view.html").string(), page);
    sum->files.push_back("view.html");
    sum->notes.insert(sum->notes.begin(), "[view.html](view.html): the worst 4 s windows of each scenario in 3D (" +
                                              std::to_string(page.clips.size()) + " clips, " + mb(ps.bytes) +
                                              "), the markers the scenario hid marked beside the model's estimates; it "
                                              "opens on " + page.clips[size_t(page.first_clip)].name);
  } catch (const core::InputError& e) {
    sum->notes.insert(sum->notes.begin(), std::string("view.html not written: ") + e.what());
    core::log_warn("evaluate --view: ", e.what());
  }
}

void ViewOptions::validate() const {
  FT_CHECK_INPUT(!inputs.empty(), "view", "no input: give session files (.h5) or evaluate report folders");
  FT_CHECK_INPUT(!out.empty(), "view", "no output: give --out VIEW.html");
  for (const std::string& s : scenarios) occlusion::parse_scenario(s);
  clip.validate();
  windows.validate();
  tracker.validate();
  scenario.validate();
}

std::string ViewSummary::text() const {
  std::string s = "wrote " + out + ": " + std::to_string(clips.size()) + (clips.size() == 1 ? " clip, " : " clips, ") +
                  std::to_string(page.frames) + " frames (" + fmt("%.2f min), ", page.minutes) + mb(page.bytes) + " (" +
                  mb(page.data_bytes) + " of data";
  if (page.minutes > 0) s += ", " + mb(int64_t(double(page.data_bytes) / page.minutes)) + " per minute";
  s += ")\n";
  for (const std::string& n : notes) s += "note: " + n + "\n";
  return s;
}

ViewSummary make_view(const ViewOptions& o) {
  o.validate();
  for (const std::string& in : o.inputs) FT_CHECK_INPUT(!core::same_path(in, o.out), o.out, "is an input of this command");
  core::check_output_file(o.out, o.force);
  view::check_page_assets(o.page);
  view::ViewPage page;
  page.created_by = "fingertrack view";
  // A track output right after the session it was made from joins that session's clip.
  struct Item {
    std::string path;
    io::Session base;
    std::optional<io::Session> pred;
    std::string pred_path;
  };
  std::vector<Item> items;
  for (const std::string& in : o.inputs) {
    if (fs::is_directory(in)) {
      FT_CHECK_INPUT(fs::exists(fs::path(in) / "report.json"), in,
                     "is a folder without report.json: give session files (.h5) or evaluate report folders");
      WorstWindows w = report_clips(in, o, &page.notes);
      if (page.clips.empty()) page.first_clip = w.first;
      for (auto& c : w.clips) page.clips.push_back(std::move(c));
      continue;
    }
    io::Session s = io::read_session(in);
    if (!items.empty() && s.has_pred() && !items.back().pred && !items.back().base.has_pred() &&
        items.back().base.num_frames == s.num_frames && items.back().base.time == s.time) {
      items.back().pred = std::move(s);
      items.back().pred_path = in;
      continue;
    }
    items.push_back({in, std::move(s), std::nullopt, ""});
  }
  for (const Item& it : items) {
    view::ViewClip c = view::clip_from_session(it.base, it.pred ? &*it.pred : nullptr, it.path, o.clip);
    c.description = it.path + (it.pred ? " + " + it.pred_path : "") + ": " + std::to_string(it.base.num_frames) +
                    fmt(" frames at %g Hz", it.base.fps);
    c.anchor = c.name;
    page.clips.push_back(std::move(c));
  }
  FT_CHECK_INPUT(!page.clips.empty(), "view", "nothing to show");
  page.title = page.clips.size() == 1 ? page.clips.front().name : "fingertrack view: " + std::to_string(page.clips.size()) + " clips";
  if (items.size() == 1 && items.front().pred && page.clips.size() == 1) page.title += " with " + items.front().pred_path;
  ViewSummary sum;
  sum.out = o.out;
  sum.page = view::write_page(o.out, page, o.page);
  for (const auto& c : page.clips) sum.clips.push_back(c.name);
  sum.notes = page.notes;
  return sum;
}

}  // namespace fingertrack::eval
