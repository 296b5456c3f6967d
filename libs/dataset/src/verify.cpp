#include "fingertrack/dataset/verify.h"

#include <algorithm>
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

std::string take_of(const ManifestEntry& e) { return fs::path(e.file).stem().string(); }
std::string manifest_dir(const Manifest& m) { return fs::path(m.path).parent_path().string(); }

}  // namespace

std::string VerifyReport::to_text() const {
  std::ostringstream o;
  for (const std::string& p : problems) o << "  " << p << "\n";
  o << "verify " << dir << ": " << sessions << " sessions, " << hashed << " hashes checked: "
    << (ok() ? "passed" : std::to_string(problems.size()) + " problem(s)") << "\n";
  return o.str();
}

std::vector<std::string> leakage_problems(const Manifest& m) {
  std::vector<std::string> out;
  if (!m.allow_subject_overlap) {
    std::map<std::string, std::set<std::string>> splits;
    for (const ManifestEntry& e : m.sessions) splits[e.subject].insert(e.split);
    for (const auto& [subject, s] : splits)
      if (s.count("train") && s.count("test"))
        out.push_back(m.path + ": subject '" + subject + "' is in train and test (allow_subject_overlap = false)");
  }
  // Ranges of one source in two sessions, from the build states.
  struct Range {
    std::string session, source, split;
    double a, b;
  };
  std::vector<Range> ranges;
  for (const ManifestEntry& e : m.sessions) {
    detail::TakeState st;
    const std::string sp = detail::state_path(manifest_dir(m), take_of(e));
    if (!detail::read_state(sp, &st) || st.source_hash.empty() || std::isnan(st.range_begin_s)) continue;
    ranges.push_back({e.file, st.source_hash, e.split, st.range_begin_s, st.range_end_s});
  }
  for (size_t i = 0; i < ranges.size(); ++i)
    for (size_t j = 0; j < i; ++j) {
      const Range &x = ranges[i], &y = ranges[j];
      if (x.source == y.source && x.a <= y.b && y.a <= x.b)
        out.push_back(m.path + ": sessions " + y.session + " (" + y.split + ") and " + x.session + " (" + x.split +
                      ") hold overlapping time ranges of one source file");
    }
  return out;
}

VerifyReport verify_dataset(const std::string& path) {
  VerifyReport rep;
  rep.dir = path;
  const Manifest m = read_manifest(path);  // schema, splits, subject overlap (throws)
  const std::string dir = manifest_dir(m);
  rep.sessions = int(m.sessions.size());
  try {
    check_manifest_sessions(m);
  } catch (const InputError& e) {
    rep.problems.push_back(e.what());
  }
  for (const ManifestEntry& e : m.sessions) {
    if (!path_exists(e.path)) {
      rep.problems.push_back(m.path + ": session " + e.file + " does not exist");
      continue;
    }
    try {
      const Session s = read_session(e.path);
      if (s.subject != e.subject)
        rep.problems.push_back(e.path + ": subject attribute '" + s.subject + "' differs from the manifest's '" + e.subject + "'");
    } catch (const InputError& x) {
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
    } catch (const InputError& x) {
      rep.problems.push_back(x.what());
    }
  }
  for (const std::string& p : leakage_problems(m)) rep.problems.push_back(p);
  if (!path_exists((fs::path(dir) / "card.md").string()) || !path_exists((fs::path(dir) / "card.json").string()))
    rep.problems.push_back(dir + ": the dataset card (card.md, card.json) is missing (run `fingertrack dataset card`)");
  return rep;
}

void SplitOptions::validate() const {
  FT_CHECK_INPUT(by == "subject" || by == "session" || by == "kfold", "--by", "must be subject, session or kfold, not '", by, "'");
  FT_CHECK_INPUT(!out.empty(), "--out", "the manifest file to write is missing");
  if (by == "kfold") {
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

SplitSummary split_dataset(const std::string& dir, const SplitOptions& o) {
  o.validate();
  Manifest m = read_manifest(dir);
  check_output_file(o.out, o.force);
  auto unit = [&](const ManifestEntry& e) { return (o.by == "subject" || (o.by == "kfold" && o.group == "subject")) ? e.subject : take_of(e); };
  std::set<std::string> units;
  for (const ManifestEntry& e : m.sessions) units.insert(unit(e));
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
  Manifest out;
  out.name = m.name;
  out.allow_subject_overlap = o.allow_subject_overlap;
  out.path = o.out;
  const fs::path out_dir = fs::absolute(o.out).parent_path();
  for (ManifestEntry e : m.sessions) {
    e.split = split_of[unit(e)];
    (e.split == "train" ? sum.train : e.split == "val" ? sum.val : sum.test) += 1;
    e.file = fs::relative(fs::absolute(e.path), out_dir).string();
    out.sessions.push_back(e);
  }
  FT_CHECK_INPUT(sum.train > 0, "--test", "the split leaves no session for train");
  // Leakage is judged on the states beside the dataset, so check with the original folder.
  Manifest probe = out;
  probe.path = m.path;
  const std::vector<std::string> leaks = leakage_problems(probe);
  FT_CHECK_INPUT(leaks.empty(), "--by " + o.by, "the split leaks: ", leaks.front().substr(m.path.size() + 2),
                 o.by == "session" ? " (split --by subject, or pass --allow-subject-overlap)" : "");
  write_manifest(o.out, out);
  return sum;
}

}  // namespace fingertrack::dataset
