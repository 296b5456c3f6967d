// `fingertrack motion import`: retarget a recording (BVH, a session of any hand model, an
// angle table) onto a hand model by geometry and write a motion file for the simulator.
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "fingertrack/core/units.h"
#include "fingertrack/sim/retarget.h"

namespace fingertrack::cli {

namespace {

void print_summary(const sim::MotionImportOptions& o, const sim::MotionImportSummary& s) {
  const sim::RetargetSummary& r = s.retarget;
  std::printf("wrote %s: %lld frames (%.1f s) of %zu DoFs from %s (%s)\n", o.output.c_str(),
              static_cast<long long>(r.frames), s.duration_s, s.joint_names.size(), o.input.c_str(), s.kind.c_str());
  std::printf("  bones mapped    %d; source %s hand%s\n", r.mapped_bones, r.source_chirality > 0 ? "right" : "left",
              r.mirrored ? ", mirrored onto the model" : "");
  std::printf("  direction fit   rms %.3f deg, max %.3f deg (segments after solving); worst segment %s %.3f deg rms\n",
              r.rms_direction_error_deg, r.max_direction_error_deg, r.worst_segment.c_str(), r.worst_segment_rms_deg);
  std::printf("  clamped         %lld values into the model's limits\n", static_cast<long long>(r.clamped_values));
  if (!s.zero_length_end_sites.empty()) {
    std::printf("  zero-length End Sites placed along their joint's offset (the joint's own rotation):");
    for (size_t i = 0; i < s.zero_length_end_sites.size(); ++i)
      std::printf("%s %s", i ? "," : "", s.zero_length_end_sites[i].c_str());
    std::printf("\n");
  }
  if (!r.unobserved_dofs.empty()) {
    std::printf("  left at 0       ");
    for (size_t i = 0; i < r.unobserved_dofs.size(); ++i)
      std::printf("%s%s", i ? ", " : "", r.unobserved_dofs[i].c_str());
    std::printf(" (no mapped joint constrains them)\n");
  }
  std::printf("  DoF range (deg)\n");
  for (size_t j = 0; j < s.joint_names.size(); ++j)
    std::printf("    %-12s %7.1f .. %6.1f%s\n", s.joint_names[j].c_str(), s.min_angles[j] * core::kDegPerRad,
                s.max_angles[j] * core::kDegPerRad,
                r.clamped_per_dof[j] ? (" (" + std::to_string(r.clamped_per_dof[j]) + " clamped)").c_str() : "");
}

}  // namespace

void add_motion_import_command(CLI::App& app) {
  auto o = std::make_shared<sim::MotionImportOptions>();
  CLI::App* sub = motion_command(app).add_subcommand(
      "import", "Retarget recorded hand motion (BVH, a fused / truth session of any hand model, an angle "
                "table) onto a hand model by geometry, and write a motion file for `simulate`");
  sub->add_option("input", o->input, "Recording: .bvh, session .h5, or angle table .csv")->required();
  sub->add_option("--hand", o->hand_model_path, "Hand model the motion is for (configs/hand/*.toml)")->required();
  sub->add_option("--bones", o->bones_path,
                  "Bone correspondence TOML ([bones] model bone = \"source joint\"); optional for a "
                  "session or table whose model has the same bone names");
  sub->add_option("--source-hand", o->source_hand_model_path, "Angle tables: the hand model the columns are of");
  sub->add_option("--out", o->output, "Motion file to write (.h5)")->required();
  sub->add_option("--units", o->metres_per_unit, "BVH: metres per length unit")->capture_default_str();
  sub->add_option("--fps", o->fps, "Angle tables without a time column: frame rate");
  sub->add_flag("--degrees", o->degrees, "Angle tables: values are degrees (default radians)");
  sub->add_option("--flexion-axis", o->retarget.flexion_axis, "The model's finger flexion axis")
      ->capture_default_str();
  sub->add_option("--max-direction-error-deg", o->max_rms_direction_error_deg,
                  "Refuse the import when a retargeted segment points further than this from the "
                  "recording's (RMS over the frames, degrees)")
      ->capture_default_str();
  sub->add_flag("--force", o->force, "Replace an existing output file");
  sub->callback([o] { print_summary(*o, sim::import_motion(*o)); });
}

}  // namespace fingertrack::cli
