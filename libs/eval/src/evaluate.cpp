#include "fingertrack/eval/evaluate.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <sstream>

#include "fingertrack/core/data_files.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/job_runner.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/progress.h"
#include "fingertrack/core/units.h"
#include "fingertrack/eval/dataset.h"
#include "fingertrack/eval/ik_method.h"
#include "fingertrack/eval/report.h"
#include "fingertrack/eval/tracker_method.h"
#include "fingertrack/eval/view.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/runtime/reference_model.h"


namespace fingertrack::eval {

namespace fs = std::filesystem;

namespace {

const char* kModelLabel = "model (tracker)";
const char* kReferenceLabel = "reference .bin (tracker)";

bool is_reference_dir(const std::string& p) {
  return fs::is_directory(p) && fs::exists(fs::path(p) / "marker_model.bin") &&
         fs::exists(fs::path(p) / "joint_model.bin") && fs::exists(fs::path(p) / "hand.csv");
}

// Dataset-order indices of the bundle's alignment markers (the markers the model aligns on).
std::vector<int> alignment_in_dataset(const runtime::ModelBundle& b, const std::vector<std::string>& names) {
  std::vector<int> out;
  for (int i : b.alignment_markers) {
    const auto it = std::find(names.begin(), names.end(), b.marker_names[size_t(i)]);
    if (it != names.end()) out.push_back(int(it - names.begin()));
  }
  return out;
}

struct Job {
  size_t scenario = 0;
  std::string label;
  std::function<std::unique_ptr<StreamMethod>()> make;
  int model = 0;   // MethodResult::model
  int run = 0;     // MethodResult::run
  size_t data = 0; // index into the evaluation's datasets
};

// One dataset of the evaluation: its split and, per scenario, the masks of its sessions
// (empty: the scenario is skipped on it).
struct EvalData {
  LoadedSplit split;
  std::vector<std::vector<occlusion::OcclusionMask>> masks;
  std::shared_ptr<const hand::HandModel> hand;  // the markers-only IK row's; null = no IK row
  std::shared_ptr<IkCalibrationCache> ik_cache = std::make_shared<IkCalibrationCache>();
};

// The models scored: --model and the --compare models (same layout as the first).
struct Models {
  runtime::ModelBundle bundle;
  std::vector<std::unique_ptr<runtime::ModelBundle>> others;
  std::vector<std::string> labels;  // per other: "gru (gru", the jobs close the parenthesis
};

bool has_recorded_occlusion(const LoadedSplit& split) {
  for (const auto& q : split.sequences)
    if (std::count(q.visible.begin(), q.visible.end(), uint8_t(0)) > 0) return true;
  return false;
}

// A dataset's split with its summary; a shifted set must have the first dataset's layout.
EvalData load_eval_data(const std::string& path, bool shifted, const std::string& split, AngleSource angles,
                        const EvalData* first, EvaluatedDataset* info) {
  EvalData d;
  d.split = load_split(path, split, angles);
  info->path = path;
  info->shifted = shifted;
  const fs::path dir = fs::is_directory(path) ? fs::path(path) : fs::path(path).parent_path();
  info->name = fs::absolute(dir).lexically_normal().filename().string();
  if (info->name.empty()) info->name = path;
  for (const auto& q : d.split.sequences) {
    info->sessions.push_back(q.name);
    info->frames += q.num_frames;
    info->complete_frames += q.num_complete();
  }
  FT_CHECK_INPUT(info->complete_frames > 0, path, "split '", split,
                 "' has no complete frames (a frame with every marker recorded): nothing to "
                 "score markers against");
  if (first) {
    const EvalSequence &a = first->split.sequences.front(), &b = d.split.sequences.front();
    const std::string m = compare_names(a.marker_names, b.marker_names, "markers");
    FT_CHECK_INPUT(m.empty(), path, "marker layout differs from --dataset (session ", a.name, "): ", m);
    if (a.has_angles() && b.has_angles()) {
      const std::string j = compare_names(a.joint_names, b.joint_names, "joint angles");
      FT_CHECK_INPUT(j.empty(), path, "joint layout differs from --dataset (session ", a.name, "): ", j);
    }
  }
  return d;
}

Models load_models(const EvaluateOptions& opt, const EvalSequence& first, EvaluationSummary* sum) {
  Models ms;
  ms.bundle = load_any_model(opt.model, opt.load_model, first.hand_model_text, &sum->model_source, &sum->notes);
  const runtime::ModelBundle& bundle = ms.bundle;
  const std::string m = compare_names(bundle.marker_names, first.marker_names, "markers");
  FT_CHECK_INPUT(m.empty(), opt.model, "marker layout does not match dataset ", opt.dataset,
                 " (session ", first.name, "): ", m);
  if (!bundle.has_joints())
    sum->notes.push_back("the model is marker-only (no joint predictor): its rows score the "
                         "filled markers only");
  if (first.has_angles() && bundle.has_joints()) {
    const std::string j = compare_names(bundle.joint_names, first.joint_names, "joint angles");
    FT_CHECK_INPUT(j.empty(), opt.model, "joint layout does not match dataset ", opt.dataset,
                   " (session ", first.name, "): ", j);
  }
  std::vector<std::string> names;
  for (const std::string& c : opt.compare) names.push_back(compare_label(c));
  for (size_t i = 0; i < opt.compare.size(); ++i) {
    std::string source;
    auto b = std::make_unique<runtime::ModelBundle>(
        load_any_model(opt.compare[i], opt.load_model, first.hand_model_text, &source, &sum->notes));
    const std::string mm = compare_names(b->marker_names, bundle.marker_names, "markers");
    FT_CHECK_INPUT(mm.empty(), opt.compare[i], "marker layout differs from --model ", opt.model, ": ", mm);
    if (b->has_joints() && bundle.has_joints()) {
      const std::string j = compare_names(b->joint_names, bundle.joint_names, "joint angles");
      FT_CHECK_INPUT(j.empty(), opt.compare[i], "joint layout differs from --model ", opt.model, ": ", j);
    }
    // Two runs of one name (runs/a/gru, runs/b/gru) are told apart by the path given.
    const std::string name =
        std::count(names.begin(), names.end(), names[i]) > 1 ? opt.compare[i] : names[i];
    ms.labels.push_back(name + " (" + to_string(b->marker_kind()));
    sum->notes.push_back("model " + std::to_string(i + 2) + ", rows '" + ms.labels.back() + ", tracker)': " +
                         opt.compare[i] + " (" + source + ", marker net " + b->describe_marker_net() + ")");
    ms.others.push_back(std::move(b));
  }
  return ms;
}

// The scenarios to run ('recorded' left out with a note when the first dataset has no
// recorded occlusion and no scenario was asked for by name).
std::vector<occlusion::ScenarioSpec> scenario_specs(const EvaluateOptions& opt, const LoadedSplit& first,
                                                    std::vector<std::string>* notes) {
  const bool explicit_scenarios = !opt.scenarios.empty();
  std::vector<occlusion::ScenarioSpec> specs;
  for (const auto& name : explicit_scenarios ? opt.scenarios : default_scenarios()) {
    const occlusion::ScenarioSpec spec = occlusion::parse_scenario(name);
    if (spec.family == occlusion::ScenarioFamily::kRecorded && !has_recorded_occlusion(first)) {
      const std::string why = "scenario 'recorded': the sessions' recorded visibility has no "
                              "occlusion to replay";
      FT_CHECK_INPUT(!explicit_scenarios, opt.dataset, why, "; use temporal-0-3s instead");
      notes->push_back(why + " (skipped)");
      continue;
    }
    specs.push_back(spec);
  }
  FT_CHECK_INPUT(!specs.empty(), "--scenario", "no scenario left to evaluate");
  return specs;
}

// The split's recorded gaps: runs of frames in which one marker was not recorded, and their
// frames (samples).
void count_recorded_gaps(const LoadedSplit& split, EvaluatedDataset* info) {
  info->recorded_gaps = info->recorded_samples = 0;
  for (const EvalSequence& q : split.sequences) {
    const int M = q.num_markers();
    for (int m = 0; m < M; ++m)
      for (int64_t t = 0; t < q.num_frames; ++t) {
        if (q.visible[size_t(t) * M + m]) continue;
        ++info->recorded_samples;
        info->recorded_gaps += t == 0 || q.visible[size_t(t - 1) * M + m];
      }
  }
}

int recorded_shifts_for(const EvaluateOptions& opt, int64_t samples) {
  if (opt.recorded_shifts > 0) return opt.recorded_shifts;
  if (samples <= 0) return 1;
  const int64_t need = (EvaluateOptions::kRecordedMinSamples + samples - 1) / samples;
  return int(std::clamp<int64_t>(need, 1, EvaluateOptions::kRecordedMaxShifts));
}

// The masks of every scenario on one dataset's sessions. Stream ids carry the dataset index
// (sets draw their own masks; the first dataset's are those of an evaluation without sets).
void make_masks(const std::vector<occlusion::ScenarioSpec>& specs, const EvaluateOptions& opt,
                occlusion::ScenarioOptions sopt, const runtime::ModelBundle& bundle,
                const std::vector<int>& align_idx, size_t data_index, EvaluatedDataset* info, EvalData* d,
                std::vector<std::string>* notes) {
  const std::vector<EvalSequence>& seqs = d->split.sequences;
  const int M = seqs.front().num_markers();
  const bool recorded = has_recorded_occlusion(d->split);
  for (const occlusion::ScenarioSpec& spec : specs) {
    d->masks.emplace_back();
    const bool replayed = spec.family == occlusion::ScenarioFamily::kRecorded;
    if (replayed && !recorded) {
      notes->push_back("scenario 'recorded' skipped on " + info->name + ": no recorded occlusion to replay");
      continue;
    }
    if (replayed) {
      count_recorded_gaps(d->split, info);
      info->recorded_shifts = sopt.recorded_shifts = recorded_shifts_for(opt, info->recorded_samples);
      notes->push_back("scenario 'recorded' on " + info->name + ": " + std::to_string(info->recorded_gaps) +
                       " recorded gaps (" + std::to_string(info->recorded_samples) +
                       " marker-frames) in the split, each session replayed " +
                       std::to_string(info->recorded_shifts) + " time" + (info->recorded_shifts == 1 ? "" : "s") +
                       " with evenly spaced time shifts (--recorded-shifts)");
    }
    const int replays = replayed ? sopt.recorded_shifts : 1;
    for (int r = 0; r < replays; ++r)  // run_method's blocks: every session, then again
      for (size_t i = 0; i < seqs.size(); ++i) {
        occlusion::MaskContext c;
        c.num_frames = seqs[i].num_frames;
        c.num_markers = M;
        c.time = seqs[i].time.data();
        c.recorded_visible = seqs[i].visible.data();
        c.stream_id = (uint64_t(data_index) << 32) | uint64_t(i);
        c.repeat = r;
        if (!bundle.marker_options.align_on_all_visible) {
          c.alignment_capable.assign(size_t(M), 0);
          for (int a : align_idx) c.alignment_capable[size_t(a)] = 1;
        }
        d->masks.back().push_back(occlusion::make_occlusion_mask(spec, sopt, c));
      }
  }
}

void add_scenario_notes(const EvaluateOptions& opt, const occlusion::ScenarioOptions& sopt,
                        const runtime::ModelBundle& bundle, size_t alignment_markers,
                        const std::vector<occlusion::ScenarioSpec>& specs, const EvalData& d,
                        std::vector<std::string>* notes) {
  const std::string capable = bundle.marker_options.align_on_all_visible
                                  ? "every marker (the model aligns on all visible markers)"
                                  : std::to_string(alignment_markers) + " alignment markers";
  notes->push_back("scenarios: seed " + std::to_string(opt.seed) + "; at least " +
                   std::to_string(sopt.min_visible) + " alignment-capable markers stay "
                   "visible (alignment-capable: " + capable + "; not enforced by 'recorded'); "
                   "temporal: per-marker visible gaps exponential with mean " +
                   std::to_string(sopt.temporal_mean_visible_s).substr(0, 4) +
                   " s, occlusions U(0, max) s");
  for (size_t i = 0; i < specs.size(); ++i) {
    if (specs[i].family != occlusion::ScenarioFamily::kTemporal) continue;
    int64_t events = 0, suppressed = 0;
    for (const auto& m : d.masks[i]) {
      events += int64_t(m.events.size());
      suppressed += m.events_suppressed;
    }
    notes->push_back(specs[i].name + ": " + std::to_string(events) + " occlusion events, " +
                     std::to_string(suppressed) + " starts refused by the visibility rule");
  }
}

std::shared_ptr<const PcaGapFiller> fit_pca(const EvaluateOptions& opt, const std::vector<std::string>& names,
                                            const std::vector<int>& align_idx, std::vector<std::string>* notes) {
  const int M = int(names.size());
  PcaOptions po = opt.pca;
  po.alignment_markers = align_idx.size() >= 3 ? align_idx : std::vector<int>{};
  std::vector<double> frames;
  std::string why;
  try {
    frames = load_complete_frames(opt.dataset, "train", names, po.max_fit_frames);
  } catch (const core::InputError& e) {
    why = e.what();
  }
  if (frames.size() < size_t(6 * M)) {
    notes->push_back("pca-gap-filler skipped: no complete train frames" +
                     (why.empty() ? std::string() : " (" + why + ")"));
    return nullptr;
  }
  PcaFitSummary fs_;
  auto pca = std::make_shared<PcaGapFiller>(PcaGapFiller::fit(frames, M, po, &fs_));
  notes->push_back("pca-gap-filler: fitted on " + std::to_string(fs_.frames_used) +
                   " complete train frames, rank " + std::to_string(fs_.rank) + " (" +
                   std::to_string(fs_.variance_kept * 100).substr(0, 6) + " % variance)");
  return pca;
}

// The reference .bin row, when the dataset has its layout (else null and a note).
std::shared_ptr<runtime::ModelBundle> load_reference_row(const EvaluateOptions& opt, const EvalSequence& first,
                                                EvaluationSummary* sum) {
  if (opt.reference_dir.empty() || sum->model_source.rfind("reference", 0) == 0) return nullptr;
  try {
    auto ref = std::make_shared<runtime::ModelBundle>(
        load_reference_bundle(opt.reference_dir, first.hand_model_text, &sum->notes));
    const std::string m = compare_names(ref->marker_names, first.marker_names, "markers");
    if (m.empty()) return ref;
    sum->notes.push_back("reference .bin row skipped: the dataset is not of the reference "
                         "layout (" + m + ")");
  } catch (const core::InputError& e) {
    sum->notes.push_back(std::string("reference .bin row skipped: ") + e.what());
  }
  return nullptr;
}

// The markers-only IK row's hand model: the dataset's own (its first session's).
std::shared_ptr<const hand::HandModel> ik_hand(const EvaluateOptions& opt, const EvalSequence& first,
                                         std::vector<std::string>* notes) {
  if (!opt.ik || !first.has_angles()) return nullptr;
  if (first.hand_model_text.empty()) {
    notes->push_back("markers-only-ik skipped: the sessions carry no hand model");
    return nullptr;
  }
  return std::make_shared<hand::HandModel>(
      hand::HandModel::parse(first.hand_model_text, first.name + " hand_model attribute"));
}

// What every job is made of.
struct Methods {
  const Models* models = nullptr;
  std::shared_ptr<runtime::ModelBundle> reference;
  bool reference_joints = false;
  std::shared_ptr<const PcaGapFiller> pca;
  runtime::TrackerOptions tracker;
  int num_markers = 0, ma_window = 20;
  bool ik_calibrate = true;
};

// Every method of one scenario on one dataset.
void add_jobs(const Methods& ms, const occlusion::ScenarioSpec& spec, size_t si, size_t di,
              const EvalData& d, std::vector<Job>* jobs) {
  if (d.masks[si].empty()) return;  // skipped on this dataset
  const bool none = spec.family == occlusion::ScenarioFamily::kPerFrame && spec.k == 0;
  const runtime::TrackerOptions base = ms.tracker;
  const runtime::ModelBundle* bundle = &ms.models->bundle;
  auto add = [&](const std::string& label, std::function<std::unique_ptr<StreamMethod>()> make, int model,
                 int run) { jobs->push_back({si, label, std::move(make), model, run, di}); };
  auto tracker_rows = [&](const runtime::ModelBundle* b, const std::string& label, const std::string& no_offsets,
                          int number) {
    add(label, [b, base, label] { return std::make_unique<TrackerMethod>(label, *b, base); }, number, number);
    add(no_offsets, [b, base, no_offsets] {
          runtime::TrackerOptions o = base;
          o.use_offsets = false;
          return std::make_unique<TrackerMethod>(no_offsets, *b, o);
        }, 0, number);
  };
  tracker_rows(bundle, kModelLabel, "model (tracker, no temporal offsets)", 1);
  for (size_t i = 0; i < ms.models->others.size(); ++i)
    tracker_rows(ms.models->others[i].get(), ms.models->labels[i] + ", tracker)",
                 ms.models->labels[i] + ", tracker, no temporal offsets)", int(i) + 2);
  // A blended model also without its blend: the network's own estimate ("direct").
  auto unblended_row = [&](const runtime::ModelBundle* b, const std::string& label, int number) {
    if (!b->classical_blend.enabled() || !base.use_classical_blend) return;
    add(label, [b, base, label] {
          runtime::TrackerOptions o = base;
          o.use_classical_blend = false;
          return std::make_unique<TrackerMethod>(label, *b, o);
        }, 0, number);
  };
  unblended_row(bundle, "model (tracker, no classical blend)", 1);
  for (size_t i = 0; i < ms.models->others.size(); ++i)
    unblended_row(ms.models->others[i].get(), ms.models->labels[i] + ", tracker, no classical blend)",
                  int(i) + 2);
  if (none && bundle->has_joints())  // post-processing changes angles only
    add("model (tracker, no finger post-processing)", [bundle, base] {
          runtime::TrackerOptions o = base;
          o.postprocess_fingers = false;
          return std::make_unique<TrackerMethod>("model (tracker, no finger post-processing)", *bundle, o);
        }, 0, 1);
  if (ms.reference) {
    const std::shared_ptr<runtime::ModelBundle> reference = ms.reference;
    const bool joints = ms.reference_joints;
    add(kReferenceLabel, [reference, joints, base] {
          return std::make_unique<TrackerMethod>(kReferenceLabel, *reference, base, joints);
        }, 0, 0);
  }
  if (d.hand) {
    const bool cal = ms.ik_calibrate;
    const std::shared_ptr<const hand::HandModel> hand = d.hand;
    const std::shared_ptr<IkCalibrationCache> cache = d.ik_cache;
    add("markers-only-ik", [hand, cal, cache] {
          IkMethodOptions io;
          io.calibrate = cal;
          io.cache = cache;
          return std::make_unique<IkMethod>(*hand, io);
        }, 0, 0);
  }
  if (none) return;  // nothing hidden: the gap fillers would only copy their input
  const int M = ms.num_markers, w = ms.ma_window;
  add("last-known-position", [M] {
        return std::make_unique<FillerMethod>(std::make_unique<LastKnownPosition>(M));
      }, 0, 0);
  add("moving-average-velocity", [M, w] {
        return std::make_unique<FillerMethod>(std::make_unique<MovingAverageVelocity>(M, w),
                                              "moving-average-velocity (" + std::to_string(w) + " frames)");
      }, 0, 0);
  add("affine-combination", [M] {
        return std::make_unique<FillerMethod>(std::make_unique<AffineCombination>(M));
      }, 0, 0);
  if (ms.pca) {
    const std::shared_ptr<const PcaGapFiller> pca = ms.pca;
    add("pca-gap-filler", [pca] {
          return std::make_unique<FillerMethod>(std::make_unique<PcaGapFiller>(*pca),
                                                "pca-gap-filler (rank " + std::to_string(pca->rank()) + ")");
        }, 0, 0);
  }
}

// Runs the jobs, a few at a time; results keep the job order.
std::vector<MethodResult> run_all(const std::vector<Job>& jobs, const std::vector<EvalData>& data,
                                  const std::vector<occlusion::ScenarioSpec>& specs,
                                  const EvaluateOptions& opt, EvaluationSummary* sum) {
  std::vector<MethodResult> results(jobs.size());
  core::Progress::Options po;
  po.unit = "runs";
  po.enabled = !opt.quiet;
  core::Progress progress("evaluate", int64_t(jobs.size()), po);
  core::JobOptions jo;
  jo.threads = opt.threads;
  jo.progress = &progress;
  jo.count_jobs = true;
  core::run_jobs(int64_t(jobs.size()), jo, [&](int64_t j, core::JobContext& ctx) {
    const Job& job = jobs[size_t(j)];
    std::unique_ptr<StreamMethod> m = job.make();
    MethodResult& r = results[size_t(j)];
    r = run_method(*m, data[job.data].split.sequences, data[job.data].masks[job.scenario],
                   specs[job.scenario].name, opt.run);
    r.model = job.model;
    r.run = job.run;
    r.dataset = int(job.data);
    if (auto* ik = dynamic_cast<IkMethod*>(m.get()); ik && job.scenario == 0)
      ctx.locked([&] {
        const std::string on = job.data == 0 ? "" : "(" + sum->datasets[job.data].name + ") ";
        for (const auto& n : ik->notes()) sum->notes.push_back("markers-only-ik " + on + n);
      });
    ctx.set_status(specs[job.scenario].name + " / " + job.label);
  });
  progress.finish();
  return results;
}

}  // namespace

runtime::ModelBundle load_any_model(const std::string& path, const ModelLoader& load, const std::string& hand_model_text,
                           std::string* source, std::vector<std::string>* notes) {
  FT_CHECK_INPUT(core::path_exists(path), path, "no such model file or run directory");
  const bool reference = is_reference_dir(path);
  if (source)
    *source = reference ? "reference pretrained .bin models" : fs::is_directory(path) ? "training run" : "model file";
  if (reference) return load_reference_bundle(path, hand_model_text, notes);
  return load ? load(path) : runtime::load_model_file(path);
}

runtime::ModelBundle load_reference_bundle(const std::string& dir, const std::string& hand_model_text,
                                  std::vector<std::string>* notes) {
  if (!hand_model_text.empty()) {
    try {
      return runtime::load_reference_model(dir, hand_model_text, "the dataset's hand model");
    } catch (const core::InputError& e) {
      if (notes)
        notes->push_back(std::string("reference models loaded without a hand model (no finger "
                                     "post-processing): ") + e.what());
    }
  }
  return runtime::load_reference_model(dir);
}

std::string describe(const runtime::TrackerOptions& o) {
  std::ostringstream d;
  d << "temporal offsets ";
  if (o.use_offsets) {
    d << "on (re-entry ";
    if (o.smooth_reentry)
      d << "decay " << o.offset_decay_m_per_s << " m/s"
        << (o.reentry_blend_while_hidden ? ", kept while hidden again" : "");
    else
      d << "jump";
    d << ", cap " << o.offset_cap_m << " m, while hidden: ";
    if (o.decay_while_occluded) d << "decayed linearly";
    if (o.hidden_offset_time_constant_s > 0.0)
      d << (o.decay_while_occluded ? ", " : "") << "fading with tau " << o.hidden_offset_time_constant_s << " s";
    if (o.hidden_offset_motion_scale_m > 0.0)
      d << (o.decay_while_occluded || o.hidden_offset_time_constant_s > 0.0 ? ", " : "")
        << "fading with the prediction's motion over " << o.hidden_offset_motion_scale_m << " m";
    if (!o.decay_while_occluded && !(o.hidden_offset_time_constant_s > 0.0) &&
        !(o.hidden_offset_motion_scale_m > 0.0))
      d << "held";
    d << ")";
  } else {
    d << "off";
  }
  d << ", finger post-processing ";
  if (o.postprocess_fingers)
    d << "on (at most " << o.max_finger_correction_rad * core::kDegPerRad
      << " deg per finger)";
  else
    d << "off";
  d << ", outlier markers ";
  if (o.reject_outliers)
    d << "rejected (alignment distances " << o.alignment_tolerance_m << " m, reach + "
      << o.reach_tolerance_m << " m)";
  else
    d << "kept";
  if (o.weight_precision == runtime::WeightPrecision::kHalf) d << ", marker net weights in half precision";
  return d.str();
}

void EvaluateOptions::validate() const {
  const std::string w = "evaluate options";
  FT_CHECK_INPUT(!model.empty(), w, "model is empty: give --model RUN|MODEL.pt");
  FT_CHECK_INPUT(!dataset.empty(), w, "dataset is empty: give --dataset D");
  FT_CHECK_INPUT(!out_dir.empty(), w, "out_dir is empty: give --out REPORT_DIR");
  FT_CHECK_INPUT(split == "train" || split == "val" || split == "test", w, "split = '", split,
                 "': must be train, val or test");
  parse_angle_source(angles, w + " angles");
  FT_CHECK_INPUT(threads >= 1 && threads <= 64, w, "threads = ", threads, ": must be in 1..64");
  FT_CHECK_INPUT(ma_window >= 1, w, "ma_window = ", ma_window, ": must be >= 1");
  for (const auto& s : scenarios) occlusion::parse_scenario(s);
  for (const auto& d : shifted)
    FT_CHECK_INPUT(!d.empty() && d != dataset, w, "shifted = '", d,
                   "': give another dataset than --dataset (a manifest file or its folder)");
  scenario.validate();
  FT_CHECK_INPUT(recorded_shifts >= 0 && recorded_shifts <= 1000, w, "recorded_shifts = ", recorded_shifts,
                 ": must be in 0..1000 (0 = enough for ", kRecordedMinSamples, " hidden samples)");
  run.validate();
  tracker.validate();
}

std::vector<std::string> default_scenarios() {
  return {"none", "reference-mix", "per-frame-k1", "per-frame-k2", "per-frame-k3",
          "per-frame-k4", "temporal-0-3s", "recorded"};
}

std::string default_reference_dir() {
  const std::string p = core::data_file("reference/pavllo2018");
  return is_reference_dir(p) ? p : "";
}

std::string default_plot_script() { return core::data_file("scripts/plot_report.py"); }

std::string compare_label(const std::string& path) {
  fs::path p = fs::path(path).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();  // "runs/gru/"
  const std::string name = p.filename().string();
  return name.empty() || name == "." ? path : name;
}

EvaluationSummary run_evaluation(const EvaluateOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  opt.validate();
  // Refuse a non-empty output folder before any work.
  if (core::path_exists(opt.out_dir)) core::prepare_output_dir(opt.out_dir, opt.force);

  EvaluationSummary sum;
  sum.model = opt.model;
  sum.dataset = opt.dataset;
  sum.split = opt.split;
  sum.seed = opt.seed;
  sum.tracker_settings = describe(opt.tracker);

  // Datasets: the in-distribution one, then the shifted sets.
  const AngleSource angles = parse_angle_source(opt.angles, "--angles");
  std::vector<EvalData> data;
  for (size_t i = 0; i <= opt.shifted.size(); ++i) {
    sum.datasets.emplace_back();
    data.push_back(load_eval_data(i == 0 ? opt.dataset : opt.shifted[i - 1], i > 0, opt.split, angles,
                                  i == 0 ? nullptr : &data.front(), &sum.datasets.back()));
  }
  {  // two folders of one name: told apart by their paths
    std::vector<std::string> names;
    for (const EvaluatedDataset& d : sum.datasets) names.push_back(d.name);
    for (EvaluatedDataset& d : sum.datasets)
      if (std::count(names.begin(), names.end(), d.name) > 1) d.name = d.path;
  }
  sum.sessions = sum.datasets[0].sessions;
  sum.frames = sum.datasets[0].frames;
  sum.complete_frames = sum.datasets[0].complete_frames;
  const EvalSequence& first = data[0].split.sequences.front();
  sum.angle_source = first.angle_source;

  // Models, scenarios and their masks (shared by every method of a dataset).
  const Models models = load_models(opt, first, &sum);
  const int M = first.num_markers();
  const std::vector<int> align_idx = alignment_in_dataset(models.bundle, first.marker_names);
  {  // more than there are: the rule could never let one of them be hidden
    const bool all = models.bundle.marker_options.align_on_all_visible;
    const int capable = all ? M : int(align_idx.size());
    FT_CHECK_INPUT(opt.scenario.min_visible <= capable, "--min-visible", opt.scenario.min_visible,
                   " alignment-capable markers must stay visible, but the model has ", capable,
                   all ? " (it aligns on every visible marker)" : " alignment markers",
                   ": no scenario could hide one of them");
  }
  const std::vector<occlusion::ScenarioSpec> specs = scenario_specs(opt, data[0].split, &sum.notes);
  for (const auto& spec : specs) sum.scenarios.push_back(spec.name);
  occlusion::ScenarioOptions sopt = opt.scenario;
  sopt.seed = opt.seed;
  sum.scenario_options = sopt;
  for (size_t d = 0; d < data.size(); ++d)
    make_masks(specs, opt, sopt, models.bundle, align_idx, d, &sum.datasets[d], &data[d], &sum.notes);
  // The report's scenario definitions are --dataset's (each set's replays are in the notes).
  sum.scenario_options.recorded_shifts = std::max(1, sum.datasets[0].recorded_shifts);
  add_scenario_notes(opt, sopt, models.bundle, align_idx.size(), specs, data[0], &sum.notes);

  // Baselines and the reference row.
  Methods methods;
  methods.models = &models;
  methods.pca = fit_pca(opt, first.marker_names, align_idx, &sum.notes);
  methods.reference = load_reference_row(opt, first, &sum);
  methods.reference_joints =
      methods.reference && first.has_angles() &&
      compare_names(methods.reference->joint_names, first.joint_names, "joint angles").empty();
  if (methods.reference && first.has_angles() && !methods.reference_joints)
    sum.notes.push_back("reference .bin row: joints not scored, its 26 outputs do not match the "
                        "dataset's joint names");
  methods.tracker = opt.tracker;
  methods.num_markers = M;
  methods.ma_window = opt.ma_window;
  methods.ik_calibrate = opt.ik_calibrate;
  for (EvalData& d : data) d.hand = ik_hand(opt, d.split.sequences.front(), &sum.notes);

  // Every method in every scenario on every dataset, then the common sample sets.
  std::vector<Job> jobs;
  for (size_t d = 0; d < data.size(); ++d)
    for (size_t si = 0; si < specs.size(); ++si) add_jobs(methods, specs[si], si, d, data[d], &jobs);
  sum.results = run_all(jobs, data, specs, opt, &sum);
  score_common_samples(&sum.results);
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  core::prepare_output_dir(opt.out_dir, opt.force);
  if (opt.view) write_evaluation_view(opt, models.bundle, data[0].split, data[0].masks, &sum);
  write_report(&sum, opt.out_dir, opt.figures, opt.python,
               opt.plot_script.empty() ? default_plot_script() : opt.plot_script);
  return sum;
}

}  // namespace fingertrack::eval
