// `fingertrack view`: one self-contained HTML page (three.js inlined, works offline) of
// sessions, track outputs or evaluate reports. The work is eval/view.h; the page viewer/.
#include <cstdio>
#include <memory>

#include "commands.h"
#include "fingertrack/eval/view.h"
#include "fingertrack/learn/export.h"
#include "tracker_options_cli.h"

namespace fingertrack::cli {

void add_view_command(CLI::App& app) {
  auto o = std::make_shared<eval::ViewOptions>();
  o->load_model = learn::load_model_path;  // a report's model may be a training run folder
  CLI::App* c = app.add_subcommand(
      "view", "Write one offline HTML page showing sessions, track outputs or an evaluate report in 3D");
  c->add_option("inputs", o->inputs,
                "Session files (.h5; a `track --h5` output right after its session joins that session's "
                "clip) or evaluate report folders")
      ->required();
  c->add_option("--out", o->out, "The page to write, e.g. view.html")->required();
  c->add_flag("--force", o->force, "Replace an existing --out");
  c->add_option("--start", o->clip.start_s, "Sessions: first second shown (on the session's /time)");
  c->add_option("--end", o->clip.end_s, "Sessions: shown up to this second (exclusive)");
  c->add_option("--max-frames", o->clip.max_frames,
                "Longer clips are decimated to every N-th frame to fit (the error plot keeps the largest "
                "value of each N)")
      ->capture_default_str();
  c->add_option("--up", o->clip.up_axis, "World up axis: z or y")->capture_default_str();
  c->add_flag("!--no-glove-only", o->clip.glove_only, "Do not draw the glove-only skeleton");
  c->add_option("--scenario", o->scenarios, "Report folders: the scenarios to show (default: the report's)")->delimiter(',');
  c->add_option("--window", o->windows.window_s, "Report folders: seconds of each worst window")->capture_default_str();
  c->add_option("--min-visible", o->scenario.min_visible, "Report folders: as evaluate --min-visible")->capture_default_str();
  c->add_option("--mean-visible-s", o->scenario.temporal_mean_visible_s, "Report folders: as evaluate --mean-visible-s")
      ->capture_default_str();
  c->add_option("--three-dir", o->page.three_dir, "Folder of three.min.js (Debian libjs-three)")->capture_default_str();
  add_tracker_options(c, &o->tracker);
  c->callback([o] { std::fputs(eval::make_view(*o).text().c_str(), stdout); });
}

}  // namespace fingertrack::cli
