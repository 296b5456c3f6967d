#pragma once
// Loading a dataset split (manifest + session files) for evaluation.
#include <string>
#include <vector>

#include "fingertrack/eval/sequence.h"

namespace fingertrack::eval {

struct LoadedSplit {
  std::string manifest_path;
  std::vector<EvalSequence> sequences;  // manifest order
};

// Every session of `split` in the manifest (file or folder). Throws InputError when the split
// is empty, a session cannot be read, has another marker / joint layout than the manifest's
// first session (for_each_session, naming both), or has angles where the first has none.
LoadedSplit load_split(const std::string& dataset, const std::string& split, AngleSource angles);

// Complete frames (all markers recorded) of a split as rows of 3M world positions in the
// given marker order, evenly subsampled to at most max_frames. Throws InputError when the
// split is empty, a session lacks one of the markers or breaks the layout rule (for_each_session).
std::vector<double> load_complete_frames(const std::string& dataset, const std::string& split,
                                         const std::vector<std::string>& marker_names,
                                         int64_t max_frames);

}  // namespace fingertrack::eval
