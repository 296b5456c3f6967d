#pragma once
// `dataset verify DIR` and `dataset split DIR`: checks and re-splits a built dataset.
#include <string>
#include <vector>

#include "fingertrack/io/manifest.h"

namespace fingertrack::dataset {

struct VerifyReport {
  std::string dir;
  int sessions = 0;
  int hashed = 0;                     // sessions whose hash was checked against the build state
  std::vector<std::string> problems;  // one line each; empty = passed
  bool ok() const { return problems.empty(); }
  std::string to_text() const;
};

// Re-checks a dataset folder (or a manifest file in one): the manifest (keys, splits,
// subject overlap), every session in full (read_session's schema checks; one marker and
// joint layout), each session's content hash against what the build recorded (when it was
// built by `dataset build`), leakage (a subject in train and test unless allowed; frames
// of one source file in two sessions), and that the card exists.
VerifyReport verify_dataset(const std::string& path);

// Leakage of a manifest: a subject in train and test (unless allowed) and, from the build
// states beside it, overlapping time ranges of one source file in two sessions. One line per
// problem.
std::vector<std::string> leakage_problems(const io::Manifest& manifest);

// A part of every take for `--by time`: fractions of its duration, [begin, end).
struct TimeRange {
  double begin = 0.0, end = 1.0;
};
// "0.7:1.0" -> {0.7, 1.0}; InputError(option, ...) unless 0 <= begin < end <= 1.
TimeRange parse_time_range(const std::string& text, const std::string& option);

struct SplitOptions {
  std::string by = "subject";     // subject | session | kfold | time
  std::vector<std::string> val, test;  // subjects (by subject) or session names (by session)
  // time: the val / test part of every take, "BEGIN:END" as fractions of its duration (val
  // optional); train is the rest. The manifest's entries carry start_s / end_s (seconds on
  // the session clock); every subject is in every split (allow_subject_overlap), and the
  // leakage checked is that of frames: no two entries share a moment of one take.
  std::string val_range, test_range;
  // time: seconds at every boundary between two pieces of a take that go to no split, so
  // that no test frame sits next to a train frame (neighbouring frames are nearly equal).
  // Taken from the piece of lower rank (train < val < test); 0 = pieces touch.
  double gap_s = 0.0;
  int folds = 0, fold = 0;        // kfold: K >= 2 folds, fold in [1, K] is test, the next is val (K >= 3)
  std::string group = "subject";  // kfold: what a fold holds: subject | session
  // A subject in train and test; also allowed when the dataset's manifest allows it.
  bool allow_subject_overlap = false;
  std::string out;                // manifest file to write (refused when it exists unless force)
  bool force = false;
  void validate() const;
};

struct SplitSummary {
  std::string out;
  int train = 0, val = 0, test = 0;  // sessions
  std::string to_text() const;
};

// Assigns the dataset's sessions (or, by time, parts of them) to splits and writes the manifest `options.out` (paths
// relative to its folder). Refuses (InputError, nothing written) a name that is not in the
// dataset, a split that leaks, or an empty train split.
SplitSummary split_dataset(const std::string& dir, const SplitOptions& options);

}  // namespace fingertrack::dataset
