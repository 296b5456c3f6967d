// Loading one take: its session (read, or imported from marker + glove files) and its fusion input.
#include "build_steps.h"

#include <filesystem>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/session.h"

namespace fingertrack::dataset::detail {

namespace fs = std::filesystem;

void load_take(const Recipe& recipe, const BuildOptions& bo, Work* w) {
  const auto t0 = std::chrono::steady_clock::now();
  const TakeSpec& k = w->spec;
  try {
    TakeState& st = w->state;
    st.take = k.name;
    st.subject = k.subject;
    st.split = k.split;
    st.session = detail::session_rel(k.name);
    if (!k.session.empty()) {
      w->session = io::read_session(k.session);
      io::Session& s = w->session;
      s.fused_angles.clear();
      s.fused_X_WH.clear();
      s.fused_valid.clear();
      s.fused_residual.clear();
      s.pred_angles.clear();
      s.pred_X_WH.clear();
      s.pred_filled.clear();
      s.session = k.name;
      s.subject = k.subject;
      w->model = std::make_unique<hand::HandModel>(
          k.hand.empty() ? hand::HandModel::parse(s.hand_model, k.session + " (attribute hand_model)") : hand::HandModel::load(k.hand));
      st.source = k.session;
      if (!s.time.empty()) {
        st.range_begin_s = s.time.front();
        st.range_end_s = s.time.back();
      }
    } else {
      w->model = std::make_unique<hand::HandModel>(hand::HandModel::load(k.hand));
      fusion::RecordingFiles files;
      files.markers = k.markers;
      files.glove = k.glove;
      files.mapping = k.map;
      fusion::ImportOptions io;
      io.marker_file.units = k.units;
      io.marker_file.rate_hz = k.marker_rate;
      io.start_s = k.start_s;
      io.end_s = k.end_s;
      io.range_name = "'" + k.key + ".start_s' / end_s";
      io.fps = k.fps;
      if (!std::isnan(k.offset_ms)) io.offset_s = k.offset_ms / 1000.0;
      io.subject = k.subject;
      io.session = k.name;
      io.created_by = bo.created_by;
      io.calibration_pose_begin_s = k.pose_begin_s;
      io.calibration_pose_end_s = k.pose_end_s;
      w->imported = std::make_unique<fusion::ImportResult>(fusion::import_files(files, *w->model, io));
      st.source = k.markers;
      st.range_begin_s = w->imported->markers_begin_s;
      st.range_end_s = w->imported->markers_end_s;
      w->session = std::move(w->imported->session);
    }
    st.source_hash = file_hash(st.source);
    // The glove offset is the import's (declared offset_ms or estimated once); a session take
    // with a declared offset_ms is not searched for another either.
    fusion::FusionOptions fo = recipe.fusion;
    if (!std::isnan(k.offset_ms)) fo.estimate_offset = false;
    w->input = fusion::prepare_fusion(w->session, *w->model, fo, k.name, &w->summary, w->imported.get());
  } catch (const core::InputError& e) {
    throw core::InputError(k.where, "take '" + k.name + "': " + e.what());
  }
  w->loaded = true;
  w->seconds += seconds_since(t0);
}

}  // namespace fingertrack::dataset::detail
