#include "fingertrack/analysis/motion_stats.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "fingertrack/core/data_files.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/process.h"
#include "fingertrack/core/units.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/motion_file.h"
#include "fingertrack/io/session.h"

namespace fingertrack::analysis {
namespace fs = std::filesystem;
namespace {

constexpr int kQuantiles = 101;
constexpr double kWindowS = 4.0;   // spectrum window (seconds): 0.25 Hz bins
constexpr int kMaxWindows = 400;   // per source, evenly spread

// Session files of a folder: its manifest's (of the split), else every .h5 in it.
std::vector<std::string> folder_sessions(const std::string& dir, const std::string& split) {
  std::vector<std::string> files;
  if (core::path_exists((fs::path(dir) / "manifest.toml").string())) {
    const io::Manifest m = io::read_manifest(dir);
    for (const io::ManifestEntry& e : m.sessions)
      if (split == "all" || e.split == split) files.push_back(e.path);
    if (files.empty())
      throw core::InputError(m.path, "no session in split '" + split + "'");
    return files;
  }
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".h5") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw core::InputError(dir, "no manifest.toml and no .h5 session files in the folder");
  return files;
}

// Runs of usable frames: finite angles (and fused/valid for fused angles).
void add_runs(const std::string& name, double fps, int J, const std::vector<float>& angles,
              const std::vector<uint8_t>* valid, int min_frames, std::vector<AngleClip>* clips) {
  const int64_t T = int64_t(angles.size()) / J;
  int64_t t = 0;
  while (t < T) {
    auto ok = [&](int64_t k) {
      if (valid && (*valid)[size_t(k)] == 0) return false;
      for (int j = 0; j < J; ++j)
        if (!std::isfinite(angles[size_t(k * J + j)])) return false;
      return true;
    };
    while (t < T && !ok(t)) ++t;
    const int64_t begin = t;
    while (t < T && ok(t)) ++t;
    const int64_t n = t - begin;
    if (n < std::max(2, min_frames)) continue;
    AngleClip c;
    c.name = begin == 0 && t == T ? name
                                  : name + "[" + std::to_string(begin) + ":" + std::to_string(t) + "]";
    c.fps = fps;
    c.num_frames = n;
    c.angles.assign(angles.begin() + begin * J, angles.begin() + t * J);
    clips->push_back(std::move(c));
  }
}

double quantile_sorted(const std::vector<float>& v, double u) {
  if (v.empty()) return 0.0;
  const double x = u * double(v.size() - 1);
  const size_t i = size_t(std::floor(x));
  const size_t k = std::min(v.size() - 1, i + 1);
  return double(v[i]) + (x - double(i)) * (double(v[k]) - double(v[i]));
}

std::vector<float> quantiles_of(std::vector<float> v) {
  std::sort(v.begin(), v.end());
  std::vector<float> q(kQuantiles);
  for (int i = 0; i < kQuantiles; ++i) q[size_t(i)] = float(quantile_sorted(v, double(i) / (kQuantiles - 1)));
  return q;
}

// Wasserstein-1 from quantile functions sampled at equal steps (trapezoid rule).
double w1(const std::vector<float>& a, const std::vector<float>& b) {
  double s = 0.0;
  const size_t n = std::min(a.size(), b.size());
  if (n < 2) return 0.0;
  for (size_t i = 0; i + 1 < n; ++i)
    s += 0.5 * (std::abs(double(a[i]) - b[i]) + std::abs(double(a[i + 1]) - b[i + 1]));
  return s / double(n - 1);
}

int find_dof(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : int(it - names.begin());
}

// Pairs by the DoF naming of configs/hand (<finger><level>.<axis>: level 1 MCP, 2 PIP,
// 3 DIP, y flexion; thumb1 CMC, thumb2 MCP, thumb3 IP, x flexion). Missing names: no pair.
std::vector<std::pair<std::string, std::pair<std::string, std::string>>> physiology_pairs() {
  std::vector<std::pair<std::string, std::pair<std::string, std::string>>> p;
  const std::vector<std::string> fingers = {"index", "middle", "ring", "pinky"};
  for (size_t f = 0; f + 1 < fingers.size(); ++f)
    p.push_back({"PIP-PIP", {fingers[f] + "2.y", fingers[f + 1] + "2.y"}});
  for (size_t f = 0; f + 1 < fingers.size(); ++f)
    p.push_back({"MCP-MCP", {fingers[f] + "1.y", fingers[f + 1] + "1.y"}});
  for (const std::string& f : fingers) p.push_back({"PIP-DIP", {f + "2.y", f + "3.y"}});
  for (const std::string& f : fingers) p.push_back({"MCP-PIP", {f + "1.y", f + "2.y"}});
  p.push_back({"thumb", {"thumb1.x", "thumb2.x"}});
  p.push_back({"thumb", {"thumb2.x", "thumb3.x"}});
  p.push_back({"thumb", {"thumb1.x", "thumb1.z"}});
  p.push_back({"thumb", {"thumb2.x", "index2.y"}});
  return p;
}

std::string fmt(double v, int prec = 2) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(prec) << v;
  return o.str();
}

}  // namespace

const double* spectrum_band_edges_hz() {
  static const double edges[kSpectrumBands + 1] = {0.0, 0.5, 1.0, 2.0, 4.0, 8.0,
                                                   std::numeric_limits<double>::infinity()};
  return edges;
}

int64_t MotionSource::num_frames() const {
  int64_t n = 0;
  for (const AngleClip& c : clips) n += c.num_frames;
  return n;
}

double MotionSource::duration_s() const {
  double s = 0.0;
  for (const AngleClip& c : clips) s += double(c.num_frames) / c.fps;
  return s;
}

void MotionStatsOptions::validate() const {
  auto fail = [](const std::string& field, const std::string& value, const std::string& rule) {
    throw core::InputError("motion stats", field + " = " + value + ": " + rule);
  };
  if (angles != "auto" && angles != "truth" && angles != "fused")
    fail("angles", angles, "must be auto, truth or fused");
  if (split != "all" && split != "train" && split != "val" && split != "test")
    fail("split", split, "must be all, train, val or test");
  if (!(max_minutes > 0.0 && max_minutes <= 1e5)) fail("max_minutes", fmt(max_minutes), "must be in (0, 100000]");
  if (min_clip_frames < 2 || min_clip_frames > 1000000)
    fail("min_clip_frames", std::to_string(min_clip_frames), "must be in [2, 1000000]");
  if (!(coverage_deg > 0.0 && coverage_deg <= 90.0)) fail("coverage_deg", fmt(coverage_deg), "must be in (0, 90]");
  if (coverage_samples < 10 || coverage_samples > 100000)
    fail("coverage_samples", std::to_string(coverage_samples), "must be in [10, 100000]");
}

MotionSource load_motion_source(const std::string& path, const MotionStatsOptions& o) {
  o.validate();
  MotionSource src;
  src.path = path;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw core::InputError(path, "no such file or folder");
  const std::vector<std::string> files =
      fs::is_directory(path, ec) ? folder_sessions(path, o.split) : std::vector<std::string>{path};
  io::SessionReadOptions ro;
  ro.markers = false;
  ro.imu = false;
  ro.pred = false;
  // A single motion file (fingertrack-motion): its angles as one clip.
  if (files.size() == 1 && !fs::is_directory(path, ec)) {
    bool is_motion = false;
    io::MotionClip clip;
    try {
      clip = io::read_motion_file(path);
      is_motion = true;
    } catch (const core::InputError&) {
      // Not a motion file: read as a session below (whose error names what is wrong).
    }
    if (is_motion) {
      src.angles = "motion";
      src.joint_names = clip.joint_names;
      add_runs(fs::path(path).filename().string(), clip.fps, clip.num_joints(), clip.angles, nullptr,
               o.min_clip_frames, &src.clips);
      if (src.clips.empty())
        throw core::InputError(path, "no run of at least " + std::to_string(o.min_clip_frames) + " frames");
      return src;
    }
  }
  for (const std::string& f : files) {
    const io::Session s = io::read_session(f, ro);
    if (src.angles.empty()) {
      src.angles = o.angles != "auto" ? o.angles : s.has_truth() ? "truth" : "fused";
      src.joint_names = s.joint_names;
    }
    if (s.joint_names != src.joint_names)
      throw core::InputError(f, "joint names differ from the first session of " + path + " (" +
                              std::to_string(s.joint_names.size()) + " vs " +
                              std::to_string(src.joint_names.size()) + " angles)");
    const bool truth = src.angles == "truth";
    if (truth ? !s.has_truth() : !s.has_fused())
      throw core::InputError(f, std::string("has no ") + (truth ? "/truth/angles" : "/fused/angles") +
                              (o.angles == "auto" ? " (as the first session of the source)" : ""));
    const std::string name = fs::path(f).filename().string();
    add_runs(name, s.fps, s.num_joints(), truth ? s.truth_angles : s.fused_angles,
             truth ? nullptr : &s.fused_valid, o.min_clip_frames, &src.clips);
  }
  if (src.clips.empty())
    throw core::InputError(path, "no run of at least " + std::to_string(o.min_clip_frames) +
                               " usable frames (finite" + (src.angles == "fused" ? ", valid" : "") +
                               " angles)");
  // Long sources: every clip keeps the same share from its start (an even spread).
  const double limit_s = o.max_minutes * 60.0;
  if (src.duration_s() > limit_s) {
    const double keep = limit_s / src.duration_s();
    const int J = int(src.joint_names.size());
    for (AngleClip& c : src.clips) {
      c.num_frames = std::max<int64_t>(std::min<int64_t>(c.num_frames, o.min_clip_frames),
                                       int64_t(std::floor(double(c.num_frames) * keep)));
      c.angles.resize(size_t(c.num_frames * J));
    }
  }
  return src;
}

namespace {

// Velocity spectrum windows: clip, first frame, length.
struct Window {
  size_t clip;
  int64_t start;
  int n;
};

// Per DoF: every usable frame's value and its speed (finite difference), and the sums of
// the moments.
struct Samples {
  Eigen::VectorXd sum;
  Eigen::MatrixXd sxx;
  std::vector<std::vector<float>> values, speeds;
};

Samples collect_samples(const MotionSource& src, int J, int64_t frames) {
  Samples smp{Eigen::VectorXd::Zero(J), Eigen::MatrixXd::Zero(J, J), std::vector<std::vector<float>>(size_t(J)),
              std::vector<std::vector<float>>(size_t(J))};
  Eigen::VectorXd& sum = smp.sum;
  Eigen::MatrixXd& sxx = smp.sxx;
  std::vector<std::vector<float>>& values = smp.values;
  std::vector<std::vector<float>>& speeds = smp.speeds;
  for (int j = 0; j < J; ++j) values[size_t(j)].reserve(size_t(frames));
  Eigen::VectorXd x(J);
  for (const AngleClip& c : src.clips) {
    for (int64_t t = 0; t < c.num_frames; ++t) {
      for (int j = 0; j < J; ++j) {
        x[j] = c.angles[size_t(t * J + j)];
        values[size_t(j)].push_back(float(x[j]));
        if (t > 0)
          speeds[size_t(j)].push_back(
              float(std::abs(x[j] - c.angles[size_t((t - 1) * J + j)]) * c.fps));
      }
      sum += x;
      sxx.noalias() += x * x.transpose();
    }
  }
  return smp;
}

struct Moments {
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
};

// Mean and covariance of the angles, their correlation and PCA.
Moments correlation_and_pca(const Samples& smp, int J, MotionStats* out) {
  MotionStats& st = *out;
  const double n = double(st.frames);
  const Eigen::VectorXd mean = smp.sum / n;
  const Eigen::MatrixXd cov = smp.sxx / n - mean * mean.transpose();
  st.correlation = Eigen::MatrixXd::Zero(J, J);
  for (int a = 0; a < J; ++a)
    for (int b = 0; b < J; ++b) {
      const double d = std::sqrt(std::max(0.0, cov(a, a)) * std::max(0.0, cov(b, b)));
      st.correlation(a, b) = a == b ? 1.0 : d > 1e-12 ? cov(a, b) / d : 0.0;
    }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  std::vector<double> ev(eig.eigenvalues().data(), eig.eigenvalues().data() + J);
  std::sort(ev.rbegin(), ev.rend());
  double total = 0.0;
  for (double& v : ev) total += (v = std::max(0.0, v));
  double acc = 0.0;
  for (int k = 0; k < std::min(J, 10); ++k) {
    acc += ev[size_t(k)];
    st.pca_explained.push_back(total > 0 ? acc / total : 1.0);
  }
  acc = 0.0;
  for (int k = 0; k < J; ++k) {
    acc += ev[size_t(k)];
    if (total <= 0 || acc / total >= 0.9) {
      st.pcs_for_90 = k + 1;
      break;
    }
  }
  return {mean, cov};
}

// Per DoF: moments, range, quantiles of the values and the speeds.
void dof_distributions(const MotionSource& src, const Moments& mo, Samples* smp, MotionStats* out) {
  MotionStats& st = *out;
  const Eigen::VectorXd& mean = mo.mean;
  const Eigen::MatrixXd& cov = mo.cov;
  const int J = int(src.joint_names.size());
  std::vector<std::vector<float>>& values = smp->values;
  std::vector<std::vector<float>>& speeds = smp->speeds;
  for (int j = 0; j < J; ++j) {
    DofStats& d = st.dofs[size_t(j)];
    d.name = src.joint_names[size_t(j)];
    d.mean = mean[j];
    d.std = std::sqrt(std::max(0.0, cov(j, j)));
    const auto [lo, hi] = std::minmax_element(values[size_t(j)].begin(), values[size_t(j)].end());
    d.min = *lo;
    d.max = *hi;
    d.quantiles = quantiles_of(std::move(values[size_t(j)]));
    d.p05 = d.quantiles[5];
    d.p50 = d.quantiles[50];
    d.p95 = d.quantiles[95];
    double s2 = 0.0;
    for (float v : speeds[size_t(j)]) s2 += double(v) * v;
    d.speed_rms = speeds[size_t(j)].empty() ? 0.0 : std::sqrt(s2 / double(speeds[size_t(j)].size()));
    d.speed_quantiles = quantiles_of(std::move(speeds[size_t(j)]));
  }
}

// Windows of kWindowS seconds (half overlap), at most kMaxWindows evenly spread.
std::vector<Window> spectrum_windows(const MotionSource& src) {
  std::vector<Window> windows;
  for (size_t c = 0; c < src.clips.size(); ++c) {
    const int n = std::max(8, int(std::lround(kWindowS * src.clips[c].fps)));
    for (int64_t s = 0; s + n + 1 <= src.clips[c].num_frames; s += n / 2) windows.push_back({c, s, n});
  }
  if (int(windows.size()) > kMaxWindows) {
    std::vector<Window> kept;
    for (int k = 0; k < kMaxWindows; ++k)
      kept.push_back(windows[size_t(double(k) * double(windows.size()) / kMaxWindows)]);
    windows = std::move(kept);
  }
  return windows;
}

// Velocity spectra: Hann windows of the first difference, so the bins are the same in Hz
// whatever the rate.
void velocity_spectra(const MotionSource& src, MotionStats* out) {
  MotionStats& st = *out;
  const int J = int(src.joint_names.size());
  const std::vector<Window> windows = spectrum_windows(src);
  struct Tables {
    std::vector<double> cosv, sinv, hann;
  };
  std::map<int, Tables> tables;  // by window length
  std::vector<std::vector<double>> band(size_t(J), std::vector<double>(kSpectrumBands, 0.0));
  std::vector<double> centroid_num(size_t(J), 0.0), power_sum(size_t(J), 0.0), v;
  const double* edges = spectrum_band_edges_hz();
  for (const Window& w : windows) {
    const AngleClip& c = src.clips[w.clip];
    const int N = w.n;
    Tables& tb = tables[N];
    if (tb.hann.empty()) {
      tb.hann.resize(size_t(N));
      tb.cosv.resize(size_t(N * (N / 2 + 1)));
      tb.sinv.resize(tb.cosv.size());
      for (int t = 0; t < N; ++t) {
        tb.hann[size_t(t)] = 0.5 - 0.5 * std::cos(2.0 * core::kPi * t / (N - 1));
        for (int k = 0; k <= N / 2; ++k) {
          tb.cosv[size_t(k * N + t)] = std::cos(2.0 * core::kPi * k * t / N);
          tb.sinv[size_t(k * N + t)] = std::sin(2.0 * core::kPi * k * t / N);
        }
      }
    }
    v.resize(size_t(N));
    for (int j = 0; j < J; ++j) {
      double m = 0.0;
      for (int t = 0; t < N; ++t) {
        const int64_t f = w.start + t;
        v[size_t(t)] = (double(c.angles[size_t((f + 1) * J + j)]) - c.angles[size_t(f * J + j)]) * c.fps;
        m += v[size_t(t)];
      }
      m /= N;
      for (int t = 0; t < N; ++t) v[size_t(t)] = (v[size_t(t)] - m) * tb.hann[size_t(t)];
      for (int k = 1; k <= N / 2; ++k) {
        double re = 0.0, im = 0.0;
        const double* cr = &tb.cosv[size_t(k * N)];
        const double* sr = &tb.sinv[size_t(k * N)];
        for (int t = 0; t < N; ++t) {
          re += v[size_t(t)] * cr[t];
          im += v[size_t(t)] * sr[t];
        }
        const double p = re * re + im * im, f = double(k) * c.fps / N;
        int b = 0;
        while (b + 1 < kSpectrumBands && f >= edges[b + 1]) ++b;
        band[size_t(j)][size_t(b)] += p;
        centroid_num[size_t(j)] += f * p;
        power_sum[size_t(j)] += p;
      }
    }
  }
  for (int j = 0; j < J; ++j) {
    DofStats& d = st.dofs[size_t(j)];
    for (int b = 0; b < kSpectrumBands; ++b)
      d.spectrum[b] = power_sum[size_t(j)] > 0 ? band[size_t(j)][size_t(b)] / power_sum[size_t(j)] : 0.0;
    d.spectrum_centroid_hz = power_sum[size_t(j)] > 0 ? centroid_num[size_t(j)] / power_sum[size_t(j)] : 0.0;
  }
}

// Even subsample of the poses for coverage.
void coverage_sample(const MotionSource& src, int64_t samples, MotionStats* out) {
  MotionStats& st = *out;
  const int J = int(src.joint_names.size());
  const int64_t K = std::min<int64_t>(samples, st.frames);
  st.sample.reserve(size_t(K * J));
  int64_t next = 0, seen = 0, taken = 0;
  for (const AngleClip& c : src.clips) {
    for (int64_t t = 0; t < c.num_frames && taken < K; ++t, ++seen) {
      if (seen < next) continue;
      st.sample.insert(st.sample.end(), c.angles.begin() + t * J, c.angles.begin() + (t + 1) * J);
      ++taken;
      next = int64_t(double(taken) * double(st.frames) / double(K));
    }
  }
}

}  // namespace

MotionStats motion_stats(const MotionSource& src, const MotionStatsOptions& o) {
  o.validate();
  const int J = int(src.joint_names.size());
  FT_CHECK_INPUT(J > 0 && src.num_frames() > 1, src.path, "has no angles to describe");
  MotionStats st;
  st.source = src.path;
  st.angles = src.angles;
  st.frames = src.num_frames();
  st.duration_s = src.duration_s();
  st.clips = int(src.clips.size());
  st.joint_names = src.joint_names;
  st.dofs.resize(size_t(J));
  Samples smp = collect_samples(src, J, st.frames);
  const Moments mo = correlation_and_pca(smp, J, &st);
  dof_distributions(src, mo, &smp, &st);
  velocity_spectra(src, &st);
  for (const auto& [group, ab] : physiology_pairs()) {
    const int a = find_dof(st.joint_names, ab.first), b = find_dof(st.joint_names, ab.second);
    if (a >= 0 && b >= 0) st.pairs.push_back({group, ab.first, ab.second, st.correlation(a, b)});
  }

  coverage_sample(src, o.coverage_samples, &st);
  return st;
}

namespace {

// Share of a's sample poses with a pose of b within `limit` RMS over the index pairs.
double coverage(const MotionStats& a, const MotionStats& b, const std::vector<std::pair<int, int>>& idx,
                double limit) {
  const int Ja = int(a.joint_names.size()), Jb = int(b.joint_names.size());
  const int64_t na = int64_t(a.sample.size()) / Ja, nb = int64_t(b.sample.size()) / Jb;
  if (na == 0 || nb == 0 || idx.empty()) return 0.0;
  const double limit2 = limit * limit * double(idx.size());
  int64_t covered = 0;
  for (int64_t i = 0; i < na; ++i) {
    const float* p = &a.sample[size_t(i * Ja)];
    for (int64_t k = 0; k < nb; ++k) {
      const float* q = &b.sample[size_t(k * Jb)];
      double d2 = 0.0;
      for (const auto& [ia, ib] : idx) {
        const double e = double(p[ia]) - q[ib];
        d2 += e * e;
        if (d2 > limit2) break;
      }
      if (d2 <= limit2) {
        ++covered;
        break;
      }
    }
  }
  return double(covered) / double(na);
}

}  // namespace

MotionComparison compare_motion(const MotionStats& a, const MotionStats& b,
                                const MotionStatsOptions& o) {
  MotionComparison c;
  std::vector<std::pair<int, int>> idx;
  for (size_t i = 0; i < a.joint_names.size(); ++i) {
    const int k = find_dof(b.joint_names, a.joint_names[i]);
    if (k < 0) {
      c.only_a.push_back(a.joint_names[i]);
    } else {
      idx.push_back({int(i), k});
      c.joint_names.push_back(a.joint_names[i]);
    }
  }
  for (const std::string& n : b.joint_names)
    if (find_dof(a.joint_names, n) < 0) c.only_b.push_back(n);
  if (idx.empty())
    throw core::InputError(b.source, "shares no joint name with " + a.source + " (first: '" +
                                   (b.joint_names.empty() ? "" : b.joint_names[0]) + "' vs '" +
                                   (a.joint_names.empty() ? "" : a.joint_names[0]) + "')");
  const int n = int(idx.size());
  Eigen::MatrixXd ca(n, n), cb(n, n);
  double sum_w = 0.0, sum_tv = 0.0;
  for (int i = 0; i < n; ++i) {
    const DofStats& da = a.dofs[size_t(idx[size_t(i)].first)];
    const DofStats& db = b.dofs[size_t(idx[size_t(i)].second)];
    DofDistance d;
    d.name = da.name;
    d.w1_deg = w1(da.quantiles, db.quantiles) * core::kDegPerRad;
    d.speed_w1_deg_s = w1(da.speed_quantiles, db.speed_quantiles) * core::kDegPerRad;
    double tv = 0.0;
    for (int k = 0; k < kSpectrumBands; ++k) tv += std::abs(da.spectrum[k] - db.spectrum[k]);
    d.spectrum_tv = 0.5 * tv;
    d.mean_diff_deg = (db.mean - da.mean) * core::kDegPerRad;
    d.std_ratio = da.std > 1e-12 ? db.std / da.std : 0.0;
    sum_w += d.w1_deg;
    sum_tv += d.spectrum_tv;
    c.w1_max_deg = std::max(c.w1_max_deg, d.w1_deg);
    c.dofs.push_back(d);
    for (int k = 0; k < n; ++k) {
      ca(i, k) = a.correlation(idx[size_t(i)].first, idx[size_t(k)].first);
      cb(i, k) = b.correlation(idx[size_t(i)].second, idx[size_t(k)].second);
    }
  }
  c.w1_mean_deg = sum_w / n;
  c.spectrum_tv_mean = sum_tv / n;
  c.correlation_fro = (cb - ca).norm();
  const double na = ca.norm(), nb = cb.norm();
  c.correlation_cmd = na > 0 && nb > 0 ? 1.0 - (ca * cb).trace() / (na * nb) : 1.0;
  for (const NamedCorrelation& p : a.pairs) {
    const int i = find_dof(b.joint_names, p.a), k = find_dof(b.joint_names, p.b);
    if (i >= 0 && k >= 0) c.pairs.push_back({p, b.correlation(i, k)});
  }
  c.pca90_a = a.pcs_for_90;
  c.pca90_b = b.pcs_for_90;
  const double limit = o.coverage_deg * core::kRadPerDeg;
  c.coverage_a_by_b = coverage(a, b, idx, limit);
  std::vector<std::pair<int, int>> rev;
  for (const auto& [i, k] : idx) rev.push_back({k, i});
  c.coverage_b_by_a = coverage(b, a, rev, limit);
  return c;
}

std::string motion_stats_json(const MotionStatsReport& r) {
  using nlohmann::ordered_json;
  ordered_json j;
  j["sources"] = ordered_json::array();
  for (const MotionStats& s : r.stats) {
    ordered_json o;
    o["source"] = s.source;
    o["angles"] = s.angles;
    o["frames"] = s.frames;
    o["duration_s"] = s.duration_s;
    o["clips"] = s.clips;
    o["pcs_for_90"] = s.pcs_for_90;
    o["pca_explained"] = s.pca_explained;
    o["dofs"] = ordered_json::array();
    for (const DofStats& d : s.dofs) {
      ordered_json e;
      e["name"] = d.name;
      e["mean_deg"] = d.mean * core::kDegPerRad;
      e["std_deg"] = d.std * core::kDegPerRad;
      e["min_deg"] = d.min * core::kDegPerRad;
      e["p05_deg"] = d.p05 * core::kDegPerRad;
      e["p50_deg"] = d.p50 * core::kDegPerRad;
      e["p95_deg"] = d.p95 * core::kDegPerRad;
      e["max_deg"] = d.max * core::kDegPerRad;
      e["speed_rms_deg_s"] = d.speed_rms * core::kDegPerRad;
      e["spectrum_band_share"] = std::vector<double>(d.spectrum, d.spectrum + kSpectrumBands);
      e["spectrum_centroid_hz"] = d.spectrum_centroid_hz;
      o["dofs"].push_back(e);
    }
    o["pairs"] = ordered_json::array();
    for (const NamedCorrelation& p : s.pairs)
      o["pairs"].push_back({{"group", p.group}, {"a", p.a}, {"b", p.b}, {"r", p.r}});
    j["sources"].push_back(o);
  }
  j["spectrum_band_edges_hz"] = std::vector<double>(spectrum_band_edges_hz(),
                                                    spectrum_band_edges_hz() + kSpectrumBands);
  if (r.compared) {
    const MotionComparison& c = r.comparison;
    ordered_json o;
    o["compared_dofs"] = c.joint_names;
    o["only_a"] = c.only_a;
    o["only_b"] = c.only_b;
    o["w1_mean_deg"] = c.w1_mean_deg;
    o["w1_max_deg"] = c.w1_max_deg;
    o["spectrum_tv_mean"] = c.spectrum_tv_mean;
    o["correlation_fro"] = c.correlation_fro;
    o["correlation_cmd"] = c.correlation_cmd;
    o["pcs_for_90"] = {c.pca90_a, c.pca90_b};
    o["coverage_a_by_b"] = c.coverage_a_by_b;
    o["coverage_b_by_a"] = c.coverage_b_by_a;
    o["dofs"] = ordered_json::array();
    for (const DofDistance& d : c.dofs)
      o["dofs"].push_back({{"name", d.name}, {"w1_deg", d.w1_deg}, {"speed_w1_deg_s", d.speed_w1_deg_s},
                           {"spectrum_tv", d.spectrum_tv}, {"mean_diff_deg", d.mean_diff_deg},
                           {"std_ratio", d.std_ratio}});
    o["pairs"] = ordered_json::array();
    for (const auto& p : c.pairs)
      o["pairs"].push_back({{"group", p.a.group}, {"a", p.a.a}, {"b", p.a.b}, {"r_a", p.a.r}, {"r_b", p.r_b}});
    j["comparison"] = o;
  }
  j["notes"] = r.notes;
  return j.dump(1) + "\n";
}

namespace {

std::string dofs_csv(const MotionStatsReport& r) {
  std::ostringstream o;
  o << "source,dof,mean_deg,std_deg,p05_deg,p50_deg,p95_deg,speed_rms_deg_s,centroid_hz";
  const double* e = spectrum_band_edges_hz();
  for (int b = 0; b < kSpectrumBands; ++b) o << ",band_" << e[b] << "_hz";
  o << "\n";
  for (size_t k = 0; k < r.stats.size(); ++k)
    for (const DofStats& d : r.stats[k].dofs) {
      o << char('A' + k) << "," << d.name << "," << d.mean * core::kDegPerRad << "," << d.std * core::kDegPerRad
        << "," << d.p05 * core::kDegPerRad << "," << d.p50 * core::kDegPerRad << "," << d.p95 * core::kDegPerRad << ","
        << d.speed_rms * core::kDegPerRad << "," << d.spectrum_centroid_hz;
      for (int b = 0; b < kSpectrumBands; ++b) o << "," << d.spectrum[b];
      o << "\n";
    }
  return o.str();
}

std::string quantiles_csv(const MotionStatsReport& r) {
  std::ostringstream o;
  o << "source,dof,kind";
  for (int i = 0; i < kQuantiles; ++i) o << ",q" << i;
  o << "\n";
  for (size_t k = 0; k < r.stats.size(); ++k)
    for (const DofStats& d : r.stats[k].dofs)
      for (int kind = 0; kind < 2; ++kind) {
        o << char('A' + k) << "," << d.name << "," << (kind == 0 ? "angle_deg" : "speed_deg_s");
        for (float q : kind == 0 ? d.quantiles : d.speed_quantiles) o << "," << q * core::kDegPerRad;
        o << "\n";
      }
  return o.str();
}

std::string correlation_csv(const MotionStats& s) {
  std::ostringstream o;
  o << "dof";
  for (const std::string& n : s.joint_names) o << "," << n;
  o << "\n";
  for (int a = 0; a < int(s.joint_names.size()); ++a) {
    o << s.joint_names[size_t(a)];
    for (int b = 0; b < int(s.joint_names.size()); ++b) o << "," << s.correlation(a, b);
    o << "\n";
  }
  return o.str();
}

std::string default_plot_script() { return core::data_file("scripts/plot_motion_stats.py"); }

}  // namespace

MotionStatsReport run_motion_stats(const MotionStatsRun& run) {
  FT_CHECK_INPUT(run.inputs.size() == 1 || run.inputs.size() == 2, "motion stats",
                 "needs one or two sources, not ", run.inputs.size());
  run.options.validate();
  if (!run.out_dir.empty()) core::prepare_output_dir(run.out_dir, run.force);
  MotionStatsReport r;
  for (const std::string& in : run.inputs)
    r.stats.push_back(motion_stats(load_motion_source(in, run.options), run.options));
  if (r.stats.size() == 2) {
    r.comparison = compare_motion(r.stats[0], r.stats[1], run.options);
    r.compared = true;
  }
  if (run.out_dir.empty()) return r;
  auto put = [&](const std::string& name, const std::string& text) {
    core::write_text_file_atomic((fs::path(run.out_dir) / name).string(), text);
    r.files.push_back(name);
  };
  put("dofs.csv", dofs_csv(r));
  put("quantiles.csv", quantiles_csv(r));
  for (size_t k = 0; k < r.stats.size(); ++k)
    put(std::string("correlation_") + char('A' + k) + ".csv", correlation_csv(r.stats[k]));
  if (run.figures) {
    const std::string script = run.plot_script.empty() ? default_plot_script() : run.plot_script;
    const core::PlotRun plot =
        core::run_plot_script(run.python, script, {run.out_dir}, (fs::path(run.out_dir) / "figures").string());
    if (!plot.ok) r.notes.push_back("figures not drawn: " + plot.problem);
    for (const std::string& f : plot.figures) r.files.push_back("figures/" + f);
    for (const std::string& n : r.notes) core::log_warn("motion stats: ", n);
  }
  r.files.push_back("stats.json");
  core::write_text_file_atomic((fs::path(run.out_dir) / "stats.json").string(), motion_stats_json(r));
  return r;
}

std::string format_motion_stats(const MotionStatsReport& r) {
  std::ostringstream o;
  for (size_t k = 0; k < r.stats.size(); ++k) {
    const MotionStats& s = r.stats[k];
    o << char('A' + k) << ": " << s.source << " (" << s.angles << " angles, " << s.frames << " frames, "
      << fmt(s.duration_s / 60.0, 1) << " min, " << s.clips << " clips); " << s.pcs_for_90
      << " PCs for 90 % of the pose variance\n";
  }
  if (r.compared) {
    const MotionComparison& c = r.comparison;
    const MotionStats &a = r.stats[0], &b = r.stats[1];
    o << "\nper DoF (B vs A)      W1 deg  speed W1 deg/s  spectrum TV  mean B-A deg  std B/A\n";
    for (const DofDistance& d : c.dofs) {
      o << "  " << std::left << std::setw(18) << d.name << std::right << std::setw(8) << fmt(d.w1_deg)
        << std::setw(16) << fmt(d.speed_w1_deg_s, 1) << std::setw(13) << fmt(d.spectrum_tv)
        << std::setw(14) << fmt(d.mean_diff_deg, 1) << std::setw(9) << fmt(d.std_ratio) << "\n";
    }
    o << "\ncorrelations               A      B\n";
    for (const auto& p : c.pairs)
      o << "  " << std::left << std::setw(8) << p.a.group << std::setw(20) << (p.a.a + "~" + p.a.b)
        << std::right << std::setw(6) << fmt(p.a.r) << " " << std::setw(6) << fmt(p.r_b) << "\n";
    o << "\nsummary: W1 mean " << fmt(c.w1_mean_deg) << " deg (max " << fmt(c.w1_max_deg)
      << "), spectrum TV mean " << fmt(c.spectrum_tv_mean) << ", correlation matrix distance "
      << fmt(c.correlation_cmd, 3) << " (Frobenius " << fmt(c.correlation_fro) << "), PCs for 90 % "
      << a.pcs_for_90 << " vs " << b.pcs_for_90 << ", coverage of A by B " << fmt(100 * c.coverage_a_by_b, 1)
      << " %, of B by A " << fmt(100 * c.coverage_b_by_a, 1) << " %\n";
    if (!c.only_a.empty() || !c.only_b.empty())
      o << "not compared: " << c.only_a.size() << " DoFs only in A, " << c.only_b.size() << " only in B\n";
  } else if (!r.stats.empty()) {
    const MotionStats& s = r.stats[0];
    o << "\nper DoF              mean deg  std deg  p05..p95 deg     speed rms deg/s  centroid Hz\n";
    for (const DofStats& d : s.dofs)
      o << "  " << std::left << std::setw(18) << d.name << std::right << std::setw(9)
        << fmt(d.mean * core::kDegPerRad, 1) << std::setw(9) << fmt(d.std * core::kDegPerRad, 1) << std::setw(9)
        << fmt(d.p05 * core::kDegPerRad, 1) << ".." << std::left << std::setw(8) << fmt(d.p95 * core::kDegPerRad, 1)
        << std::right << std::setw(14) << fmt(d.speed_rms * core::kDegPerRad, 1) << std::setw(13)
        << fmt(d.spectrum_centroid_hz) << "\n";
    o << "\ncorrelations\n";
    for (const NamedCorrelation& p : s.pairs)
      o << "  " << std::left << std::setw(8) << p.group << std::setw(20) << (p.a + "~" + p.b) << std::right
        << std::setw(6) << fmt(p.r) << "\n";
  }
  for (const std::string& n : r.notes) o << "note: " << n << "\n";
  if (!r.files.empty()) o << "wrote " << r.files.size() << " files\n";
  return o.str();
}

}  // namespace fingertrack::analysis
