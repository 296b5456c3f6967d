#include "fingertrack/dataset/verify.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/dataset/build.h"
#include "fingertrack/io/session.h"
#include "internal.h"

namespace fingertrack::dataset {

namespace fs = std::filesystem;

namespace {

std::string take_of(const io::ManifestEntry& e) { return fs::path(e.file).stem().string(); }
std::string manifest_dir(const io::Manifest& m) { return fs::path(m.path).parent_path().string(); }

}  // namespace

std::string VerifyReport::to_text() const {
  std::ostringstream o;
  for (const std::string& p : problems) o << "  " << p << "\n";
  o << "verify " << dir << ": " << sessions << " sessions, " << hashed << " hashes checked: "
    << (ok() ? "passed" : std::to_string(problems.size()) + " problem(s)") << "\n";
  return o.str();
}

std::vector<std::string> leakage_problems(const io::Manifest& m) {
  std::vector<std::string> out;
  if (!m.allow_subject_overlap) {
    std::map<std::string, std::set<std::string>> splits;
    for (const io::ManifestEntry& e : m.sessions) splits[e.subject].insert(e.split);
    for (const auto& [subject, s] : splits)
      if (s.count("train") && s.count("test"))
        out.push_back(m.path + ": subject '" + subject + "' is in train and test (allow_subject_overlap = false)");
  }
  // Ranges of one source in two sessions, from the build states.
  // An entry's own time range (on the session clock, which starts at the take's first frame)
  // narrows the source range its build state records. Pieces of one session file are
  // disjoint by the manifest's rules (read_manifest), so only other sessions are compared.
  struct Range {
    std::string session, path, source, split;
    double a, b;
  };
  std::vector<Range> ranges;
  for (const io::ManifestEntry& e : m.sessions) {
    detail::TakeState st;
    const std::string sp = detail::state_path(manifest_dir(m), take_of(e));
    if (!detail::read_state(sp, &st) || st.source_hash.empty() || std::isnan(st.range_begin_s)) continue;
    double a = st.range_begin_s, b = st.range_end_s;
    if (!std::isnan(e.start_s)) a = std::max(a, st.range_begin_s + e.start_s);
    if (!std::isnan(e.end_s)) b = std::min(b, st.range_begin_s + e.end_s);
    ranges.push_back({e.label(), e.path, st.source_hash, e.split, a, b});
  }
  for (size_t i = 0; i < ranges.size(); ++i)
    for (size_t j = 0; j < i; ++j) {
      const Range &x = ranges[i], &y = ranges[j];
      if (x.source == y.source && x.path != y.path && x.a <= y.b && y.a <= x.b)
        out.push_back(m.path + ": sessions " + y.session + " (" + y.split + ") and " + x.session + " (" + x.split +
                      ") hold overlapping time ranges of one source file");
    }
  return out;
}

VerifyReport verify_dataset(const std::string& path) {
  VerifyReport rep;
  rep.dir = path;
  const io::Manifest m = io::read_manifest(path);  // schema, splits, subject overlap (throws)
  const std::string dir = manifest_dir(m);
  rep.sessions = int(m.sessions.size());
  try {
    io::check_manifest_sessions(m);
  } catch (const core::InputError& e) {
    rep.problems.push_back(e.what());
  }
  for (const io::ManifestEntry& e : m.sessions) {
    if (!core::path_exists(e.path)) {
      rep.problems.push_back(m.path + ": session " + e.file + " does not exist");
      continue;
    }
    try {
      const io::Session s = io::read_session(e.path);
      if (s.subject != e.subject)
        rep.problems.push_back(e.path + ": subject attribute '" + s.subject + "' differs from the manifest's '" + e.subject + "'");
    } catch (const core::InputError& x) {
      rep.problems.push_back(x.what());
      continue;
    }
    detail::TakeState st;
    try {
      if (detail::read_state(detail::state_path(dir, take_of(e)), &st)) {
        ++rep.hashed;
        if (file_hash(e.path) != st.session_hash)
          rep.problems.push_back(e.path + ": content hash differs from the one recorded when it was built (" +
                                 detail::state_path(dir, take_of(e)) + ")");
        if (st.split != e.split || st.subject != e.subject) {
          // A re-split manifest may move sessions; the subject must still agree.
          if (st.subject != e.subject) rep.problems.push_back(e.path + ": subject differs from its build state");
        }
      }
    } catch (const core::InputError& x) {
      rep.problems.push_back(x.what());
    }
  }
  for (const std::string& p : leakage_problems(m)) rep.problems.push_back(p);
  if (!core::path_exists((fs::path(dir) / "card.md").string()) || !core::path_exists((fs::path(dir) / "card.json").string()))
    rep.problems.push_back(dir + ": the dataset card (card.md, card.json) is missing (run `fingertrack dataset card`)");
  return rep;
}

TimeRange parse_time_range(const std::string& text, const std::string& option) {
  TimeRange r;
  char tail = 0;
  FT_CHECK_INPUT(std::sscanf(text.c_str(), "%lf:%lf%c", &r.begin, &r.end, &tail) == 2, option,
                 "expected BEGIN:END as fractions of each take (e.g. 0.7:1.0), not '", text, "'");
  FT_CHECK_INPUT(std::isfinite(r.begin) && std::isfinite(r.end) && 0.0 <= r.begin && r.begin < r.end && r.end <= 1.0,
                 option, "'", text, "': expected 0 <= BEGIN < END <= 1 (fractions of each take)");
  return r;
}

void SplitOptions::validate() const {
  FT_CHECK_INPUT(by == "subject" || by == "session" || by == "kfold" || by == "time", "--by",
                 "must be subject, session, kfold or time, not '", by, "'");
  FT_CHECK_INPUT(!out.empty(), "--out", "the manifest file to write is missing");
  FT_CHECK_INPUT(by == "time" || (val_range.empty() && test_range.empty()), "--test-range",
                 "--val-range / --test-range go with --by time");
  FT_CHECK_INPUT(std::isfinite(gap_s) && gap_s >= 0.0, "--gap-s", gap_s, ": must be finite and >= 0");
  FT_CHECK_INPUT(by == "time" || gap_s == 0.0, "--gap-s", "goes with --by time");
  if (by == "time") {
    FT_CHECK_INPUT(val.empty() && test.empty(), "--test", "--by time splits every take by --val-range / --test-range");
    FT_CHECK_INPUT(!test_range.empty(), "--test-range", "--by time needs the test part of each take (e.g. 0.8:1.0)");
    const TimeRange t = parse_time_range(test_range, "--test-range");
    if (!val_range.empty()) {
      const TimeRange v = parse_time_range(val_range, "--val-range");
      FT_CHECK_INPUT(!(v.begin < t.end && t.begin < v.end), "--test-range", test_range, " overlaps --val-range ",
                     val_range, ": those frames of every take would be in val and test");
      FT_CHECK_INPUT((v.end - v.begin) + (t.end - t.begin) < 1.0 - 1e-9, "--val-range", val_range, " and --test-range ",
                     test_range, " cover every take: nothing is left for train");
    } else {
      FT_CHECK_INPUT(!(t.begin == 0.0 && t.end == 1.0), "--test-range", "0:1 leaves nothing for train");
    }
  } else if (by == "kfold") {
    FT_CHECK_INPUT(folds >= 2, "--folds", "kfold needs at least 2 folds, not ", folds);
    FT_CHECK_INPUT(fold >= 1 && fold <= folds, "--fold", "must be in [1, ", folds, "], not ", fold);
    FT_CHECK_INPUT(group == "subject" || group == "session", "--group", "must be subject or session, not '", group, "'");
    FT_CHECK_INPUT(val.empty() && test.empty(), "--test", "kfold chooses val and test itself");
  } else {
    FT_CHECK_INPUT(!test.empty(), "--test", "name the ", by, "s of the test split");
  }
}

std::string SplitSummary::to_text() const {
  std::ostringstream o;
  o << "split written to " << out << ": " << train << " train, " << val << " val, " << test << " test sessions\n";
  return o.str();
}

namespace {

// --by time: every entry cut into pieces at the fractions of its time span (first frame to
// one frame period past the last), val and test where asked, train around them.
io::Manifest split_by_time(const io::Manifest& m, const SplitOptions& o, SplitSummary* sum) {
  const TimeRange test = parse_time_range(o.test_range, "--test-range");
  std::vector<std::pair<TimeRange, std::string>> parts = {{test, "test"}};
  if (!o.val_range.empty()) parts.push_back({parse_time_range(o.val_range, "--val-range"), "val"});
  std::sort(parts.begin(), parts.end(), [](const auto& a, const auto& b) { return a.first.begin < b.first.begin; });
  std::vector<std::pair<TimeRange, std::string>> pieces;  // in time order, train filling the gaps
  double at = 0.0;
  for (const auto& p : parts) {
    if (p.first.begin > at) pieces.push_back({TimeRange{at, p.first.begin}, "train"});
    pieces.push_back(p);
    at = p.first.end;
  }
  if (at < 1.0) pieces.push_back({TimeRange{at, 1.0}, "train"});
  io::Manifest out;
  io::SessionReadOptions ro;
  ro.imu = ro.truth = ro.fused = ro.pred = false;
  for (const io::ManifestEntry& e : m.sessions) {
    const io::Session s = io::read_entry_session(e, ro);
    FT_CHECK_INPUT(s.num_frames > 0, e.path, "has no frames to split by time");
    const double t0 = s.time.front(), t1 = s.time.back() + 1.0 / s.fps, span = t1 - t0;
    std::vector<io::ManifestEntry> xs;
    for (const auto& [r, split] : pieces) {
      io::ManifestEntry x = e;
      x.split = split;
      // The ends of the take keep the entry's own bounds (open = the whole file).
      x.start_s = r.begin == 0.0 ? e.start_s : t0 + r.begin * span;
      x.end_s = r.end == 1.0 ? e.end_s : t0 + r.end * span;
      xs.push_back(x);
    }
    auto rank = [](const std::string& split) { return split == "train" ? 0 : split == "val" ? 1 : 2; };
    for (size_t i = 0; i + 1 < xs.size() && o.gap_s > 0.0; ++i) {
      if (rank(xs[i].split) < rank(xs[i + 1].split))
        xs[i].end_s -= o.gap_s;
      else
        xs[i + 1].start_s += o.gap_s;
    }
    for (size_t i = 0; i < xs.size(); ++i) {
      const io::ManifestEntry& x = xs[i];
      const TimeRange& r = pieces[i].first;
      const std::string& split = x.split;
      int64_t frames = 0;
      for (double t : s.time) frames += !(t < x.start_s) && !(t >= x.end_s);
      FT_CHECK_INPUT(frames > 0, split == "train" ? "--test-range" : "--" + split + "-range", "the ", split, " part ",
                     r.begin, ":", r.end, " of session ", e.label(), " (", s.num_frames, " frames) holds no frame",
                     o.gap_s > 0.0 ? " after the --gap-s" : "");
      (split == "train" ? sum->train : split == "val" ? sum->val : sum->test) += 1;
      out.sessions.push_back(x);
    }
  }
  return out;
}

}  // namespace

SplitSummary split_dataset(const std::string& dir, const SplitOptions& o) {
  o.validate();
  io::Manifest m = io::read_manifest(dir);
  core::check_output_file(o.out, o.force);
  if (o.by == "time") {
    SplitSummary sum;
    sum.out = o.out;
    io::Manifest out = split_by_time(m, o, &sum);
    out.name = m.name;
    // Every subject is in every split by construction; leakage is judged on the frames.
    out.allow_subject_overlap = true;
    const fs::path out_dir = fs::absolute(o.out).parent_path();
    for (io::ManifestEntry& e : out.sessions) e.file = fs::relative(fs::absolute(e.path), out_dir).string();
    io::Manifest probe = out;
    probe.path = m.path;
    const std::vector<std::string> leaks = leakage_problems(probe);
    FT_CHECK_INPUT(leaks.empty(), "--by time", "the split leaks: ", leaks.front().substr(m.path.size() + 2));
    io::write_manifest(o.out, out);
    return sum;
  }
  auto unit = [&](const io::ManifestEntry& e) { return (o.by == "subject" || (o.by == "kfold" && o.group == "subject")) ? e.subject : take_of(e); };
  std::set<std::string> units;
  for (const io::ManifestEntry& e : m.sessions) units.insert(unit(e));
  std::map<std::string, std::string> split_of;
  if (o.by == "kfold") {
    const std::vector<std::string> u(units.begin(), units.end());
    FT_CHECK_INPUT(int(u.size()) >= o.folds, "--folds", o.folds, " folds need at least as many ", o.group, "s; the dataset has ", u.size());
    for (size_t i = 0; i < u.size(); ++i) {
      const int f = int(i % size_t(o.folds)) + 1;
      split_of[u[i]] = f == o.fold ? "test" : (o.folds >= 3 && f == o.fold % o.folds + 1) ? "val" : "train";
    }
  } else {
    for (const std::string& x : units) split_of[x] = "train";
    auto assign = [&](const std::vector<std::string>& names, const char* split, const char* opt) {
      for (const std::string& n : names) {
        FT_CHECK_INPUT(units.count(n), opt, "'", n, "' is not a ", o.by, " of ", m.path);
        FT_CHECK_INPUT(split_of[n] == "train", opt, "'", n, "' is in two splits");
        split_of[n] = split;
      }
    };
    assign(o.val, "val", "--val");
    assign(o.test, "test", "--test");
  }
  SplitSummary sum;
  sum.out = o.out;
  io::Manifest out;
  out.name = m.name;
  // What the dataset's own manifest allows, a re-split of it allows too.
  out.allow_subject_overlap = o.allow_subject_overlap || m.allow_subject_overlap;
  out.path = o.out;
  const fs::path out_dir = fs::absolute(o.out).parent_path();
  for (io::ManifestEntry e : m.sessions) {
    e.split = split_of[unit(e)];
    (e.split == "train" ? sum.train : e.split == "val" ? sum.val : sum.test) += 1;
    e.file = fs::relative(fs::absolute(e.path), out_dir).string();
    out.sessions.push_back(e);
  }
  FT_CHECK_INPUT(sum.train > 0, "--test", "the split leaves no session for train");
  // Leakage is judged on the states beside the dataset, so check with the original folder.
  io::Manifest probe = out;
  probe.path = m.path;
  const std::vector<std::string> leaks = leakage_problems(probe);
  FT_CHECK_INPUT(leaks.empty(), "--by " + o.by, "the split leaks: ", leaks.front().substr(m.path.size() + 2),
                 o.by == "session" ? " (split --by subject, or pass --allow-subject-overlap)" : "");
  io::write_manifest(o.out, out);
  return sum;
}

}  // namespace fingertrack::dataset
