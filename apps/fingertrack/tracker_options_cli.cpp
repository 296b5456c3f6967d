#include "tracker_options_cli.h"

#include "fingertrack/core/units.h"

namespace fingertrack::cli {

void add_tracker_options(CLI::App* app, runtime::TrackerOptions* o) {
  app->add_option("--offset-decay", o->offset_decay_m_per_s,
                  "Temporal offsets: re-entry blend decay, m/s")
      ->capture_default_str();
  app->add_option("--offset-cap", o->offset_cap_m, "Temporal offsets: largest offset, m")
      ->capture_default_str();
  app->add_option("--max-gap", o->max_gap_s,
                  "Restart the temporal logic after a gap longer than this, s (0 = never)")
      ->capture_default_str();
  app->add_flag("--decay-while-occluded", o->decay_while_occluded,
                "Temporal offsets: also decay the offset of a marker that stays hidden");
  app->add_option("--hidden-offset-tau", o->hidden_offset_time_constant_s,
                  "Temporal offsets: time constant (s) with which the offset of a marker that "
                  "stays hidden fades (0 = held, the reference)")
      ->capture_default_str();
  app->add_option("--hidden-offset-motion", o->hidden_offset_motion_scale_m,
                  "Temporal offsets: the offset of a marker that stays hidden also fades with "
                  "the marker net's motion of it, by exp(-motion / this), m (0 = off)")
      ->capture_default_str();
  app->add_option_function<double>(
         "--max-finger-correction-deg",
         [o](double deg) { o->max_finger_correction_rad = deg * core::kRadPerDeg; },
         "Finger-direction post-processing: largest rotation applied to one finger, degrees "
         "(default 2; 180 never clamps, as the reference)")
      ->check(
          [](const std::string& s) {
            double deg = -1.0;
            return CLI::detail::lexical_cast(s, deg) && deg >= 0.0 && deg <= 180.0
                       ? std::string()
                       : s + " is not in [0, 180] degrees";
          },
          "DEGREES");
  app->add_option("--alignment-tolerance", o->alignment_tolerance_m,
                  "Outliers: change (m) of a distance between alignment markers beyond which one "
                  "of them is rejected (or the frame held)")
      ->capture_default_str();
  app->add_option("--alignment-reanchor", o->alignment_reanchor_s,
                  "Outliers: after the alignment markers have failed the distance test this "
                  "long (s) while keeping their own distances, those become the reference "
                  "(another hand size; 0 = always the model's template)")
      ->capture_default_str();
  app->add_option("--reach-tolerance", o->reach_tolerance_m,
                  "Outliers: distance (m) beyond a marker's reach in the hand model at which it "
                  "is rejected")
      ->capture_default_str();
  app->add_flag("!--no-outlier-rejection", o->reject_outliers,
                "Use every visible marker, even one that cannot belong to the hand");
  app->add_flag("--reentry-blend-while-hidden", o->reentry_blend_while_hidden,
                "Temporal offsets: a marker hidden again keeps the smoothing of its last "
                "reappearance (smoother; larger errors when markers flicker)");
  app->add_flag("!--no-offsets", o->use_offsets, "Disable the temporal offsets");
  app->add_flag("!--no-classical-blend", o->use_classical_blend,
                "Report the network's estimate of hidden markers alone, without the model's "
                "calibrated blend with the affine combination");
  app->add_flag("!--no-postprocess", o->postprocess_fingers,
                "Disable the finger-direction post-processing");
  app->add_option_function<std::string>(
         "--weight-precision",
         [o](const std::string& text) {
           o->weight_precision = runtime::parse_weight_precision(text, "--weight-precision");
         },
         std::string("Precision of the networks' weights per frame: float or half (the marker "
                     "net's in IEEE half, float accumulation: faster, the outputs move a little; "
                     "default ") +
             to_string(o->weight_precision) + ")");
}

}  // namespace fingertrack::cli
