// The output folder of a build: claimed for one recipe, checked, cleaned of removed takes.
#include "build_steps.h"

#include <filesystem>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"

namespace fingertrack::dataset::detail {

namespace fs = std::filesystem;

namespace {

// Which recipe a folder was built from (its stale-take cleanup must not touch another's).
fs::path owner_file(const std::string& dir) { return fs::path(dir) / ".build" / "recipe-name"; }

}  // namespace

void claim_out_dir(const std::string& dir, const std::string& name) {
  std::error_code ec;
  fs::create_directories(fs::path(dir) / ".build", ec);
  FT_CHECK_INPUT(!ec, dir, "cannot create the output folder: ", ec.message());
  if (!core::path_exists(owner_file(dir).string())) core::write_text_file_atomic(owner_file(dir).string(), name);
}

// The output folder: new, empty, or a previous build of the same recipe (it holds .build).
void check_out_dir(const std::string& dir, const std::string& name) {
  std::error_code ec;
  // A new folder is created with its parents when the first take is written (claim_out_dir).
  if (!fs::exists(dir, ec)) {
    for (fs::path p = fs::absolute(dir).parent_path(); !p.empty(); p = p.parent_path()) {
      if (fs::exists(p, ec)) {
        FT_CHECK_INPUT(fs::is_directory(p, ec), dir, "cannot be created: ", p.string(), " is not a folder");
        break;
      }
      if (p == p.parent_path()) break;
    }
    return;
  }
  FT_CHECK_INPUT(fs::is_directory(dir, ec), dir, "is not a folder");
  if (fs::exists(fs::path(dir) / ".build", ec)) {
    const std::string owner = core::path_exists(owner_file(dir).string()) ? core::read_text_file(owner_file(dir).string()) : name;
    FT_CHECK_INPUT(owner == name, dir, "holds dataset '", owner, "', built from another recipe than '", name,
                   "' (give each dataset its own folder)");
    return;
  }
  FT_CHECK_INPUT(fs::is_empty(dir, ec), dir, "holds files that no dataset build wrote (give an empty or new folder)");
}

// Removes what a previous build wrote for takes the recipe no longer has.
void remove_stale(const std::string& out_dir, const std::set<std::string>& names) {
  std::error_code ec;
  if (!fs::is_directory(detail::state_dir(out_dir), ec)) return;
  for (const auto& e : fs::directory_iterator(detail::state_dir(out_dir), ec)) {
    if (e.path().extension() != ".toml") continue;
    const std::string take = e.path().stem().string();
    if (names.count(take)) continue;
    const fs::path session = fs::path(out_dir) / detail::session_rel(take);
    fs::remove(session, ec);
    fs::remove(fusion::summary_path(session.string()), ec);
    fs::remove(e.path(), ec);
    core::log_info("removed take '", take, "' (no longer in the recipe)");
  }
}

}  // namespace fingertrack::dataset::detail
