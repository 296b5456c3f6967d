// The end of a build: the manifest (and card) written, or found up to date.
#include "build_steps.h"

#include <filesystem>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/dataset/card.h"
#include "fingertrack/io/manifest.h"

namespace fingertrack::dataset::detail {

namespace fs = std::filesystem;

namespace {

io::Manifest make_manifest(const Recipe& recipe, const std::vector<TakeSpec>& takes) {
  io::Manifest m;
  m.name = recipe.name;
  m.allow_subject_overlap = recipe.allow_subject_overlap;
  for (const TakeSpec& t : takes) {
    io::ManifestEntry e;
    e.file = detail::session_rel(t.name);
    e.subject = t.subject;
    e.split = t.split;
    m.sessions.push_back(e);
  }
  return m;
}

}  // namespace

bool manifest_matches(const Recipe& recipe, const std::vector<TakeSpec>& takes, const std::string& out_dir) {
  const std::string path = (fs::path(out_dir) / "manifest.toml").string();
  if (!core::path_exists(path)) return false;
  const io::Manifest want = make_manifest(recipe, takes);
  io::Manifest have;
  try {
    have = io::read_manifest(path);
  } catch (const core::InputError&) {
    return false;
  }
  if (have.name != want.name || have.allow_subject_overlap != want.allow_subject_overlap ||
      have.sessions.size() != want.sessions.size())
    return false;
  for (size_t i = 0; i < want.sessions.size(); ++i) {
    const io::ManifestEntry &a = want.sessions[i], &b = have.sessions[i];
    if (a.file != b.file || a.subject != b.subject || a.split != b.split) return false;
  }
  return true;
}

void finalize(const Recipe& recipe, const std::vector<TakeSpec>& takes, const BuildOptions& bo, BuildSummary* sum) {
  const io::Manifest m = make_manifest(recipe, takes);
  sum->manifest_path = (fs::path(bo.out_dir) / "manifest.toml").string();
  io::write_manifest(sum->manifest_path, m);
  if (bo.card) {
    CardOptions co;
    co.figures = true;
    write_card(bo.out_dir, compute_card(io::read_manifest(sum->manifest_path)), co);
  }
  sum->finalized = true;
  sum->card = bo.card;
}

}  // namespace fingertrack::dataset::detail
