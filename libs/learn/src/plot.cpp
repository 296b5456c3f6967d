#include "fingertrack/learn/plot.h"

#include "fingertrack/core/data_files.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/process.h"

namespace fingertrack::learn {

std::string default_plot_script() { return core::data_file("scripts/plot_training.py"); }
std::string default_train_config() { return core::data_file("configs/train/reference.toml"); }

bool plot_training_curve(const OutputOptions& options, const std::string& csv_path,
                         const std::string& png_path, const std::string& title) {
  const std::string script = options.plot_script.empty() ? default_plot_script() : options.plot_script;
  core::AtomicOutput out(png_path);
  const core::PlotRun plot = core::run_plot_script(options.python, script, {csv_path, out.temp_path(), "--title", title});
  if (!plot.ok) {
    core::log_warn("training curve not drawn: ", plot.problem);
    return false;
  }
  if (!core::path_exists(out.temp_path())) {
    core::log_warn("training curve not drawn: ", script, " wrote no figure");
    return false;
  }
  try {
    out.commit();
  } catch (const core::InputError& e) {
    core::log_warn("training curve not drawn: ", e.what());
    return false;
  }
  return true;
}

}  // namespace fingertrack::learn
