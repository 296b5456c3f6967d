#include "fingertrack/view/dataset_view.h"

#include <cstdio>
#include <filesystem>

#include "fingertrack/core/error.h"

namespace fingertrack::view {

ViewPage dataset_sample_page(const io::Manifest& manifest, double sample_s) {
  ViewPage page;
  page.title = "dataset " + manifest.name + ": a sample of each split";
  page.created_by = "fingertrack dataset card";
  for (const char* split : {"train", "val", "test"}) {
    const std::vector<const io::ManifestEntry*> entries = manifest.split(split);
    if (entries.empty()) continue;
    const io::Session s = io::read_entry_session(*entries.front());
    ClipOptions o;
    if (s.num_frames > 0 && s.time.back() - s.time.front() > sample_s) {
      const double mid = 0.5 * (s.time.front() + s.time.back());
      o.start_s = mid - 0.5 * sample_s;
      o.end_s = mid + 0.5 * sample_s;
    }
    ViewClip c = clip_from_session(s, nullptr, entries.front()->path, o);
    c.name = std::string(split) + ": " + s.session;
    c.anchor = split;
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s, %.1f-%.1f s (the middle of the split's first session)", entries.front()->label().c_str(),
                  c.time.front(), c.time.back());
    c.description = buf;
    page.clips.push_back(std::move(c));
  }
  return page;
}

bool write_dataset_view(const std::string& dir, std::string* note, const PageOptions& options) {
  try {
    check_page_assets(options);
    const ViewPage page = dataset_sample_page(io::read_manifest(dir));
    if (page.clips.empty()) {
      *note = "no view: no split has a session";
      return false;
    }
    write_page((std::filesystem::path(dir) / "view.html").string(), page, options);
    return true;
  } catch (const core::InputError& e) {
    *note = std::string("no view.html: ") + e.what();
    return false;
  }
}

}  // namespace fingertrack::view
