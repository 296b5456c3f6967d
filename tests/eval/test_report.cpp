// Report files: tables carry dataset, model, scenario and seed; both marker families are
// labelled; the paper's figures sit beside ours.
#include "fingertrack/eval/report.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "fingertrack/core/units.h"

namespace fingertrack::eval {
namespace {

EvaluationSummary summary() {
  EvaluationSummary s;
  s.model = "run1";
  s.model_source = "training run";
  s.dataset = "ds/manifest.toml";
  s.split = "test";
  s.seed = 7;
  s.scenarios = {"temporal-0-3s"};
  MethodResult r;
  r.method = "last-known-position";
  r.scenario = "temporal-0-3s";
  r.has_markers = true;
  r.marker_names = {"A"};
  r.per_marker.assign(1, MarkerErrorAccumulator());
  r.by_time_since_occlusion.assign(3, MarkerErrorAccumulator());
  const double e[3] = {0.03, 0.04, 0.0};  // 5 cm
  r.occluded.add(e);
  r.all.add(e);
  r.per_marker[0].add(e);
  r.by_time_since_occlusion[1].add(e);
  s.results.push_back(r);
  MethodResult j;
  j.method = "model (tracker)";
  j.scenario = "temporal-0-3s";
  j.has_joints = true;
  j.joints.emplace(std::vector<std::string>{"index1.x"}, std::vector<std::string>{}, true);
  j.joints_occluded_frames.emplace(std::vector<std::string>{"index1.x"});
  const double pred = 0.1, truth = 0.0;
  j.joints->add_frame(&pred, &truth);
  s.results.push_back(j);
  return s;
}

TEST(Report, CsvRowsCarryTheirContext) {
  const std::string m = markers_csv(summary());
  EXPECT_NE(m.find("ds/manifest.toml,run1,7,temporal-0-3s,last-known-position,occluded,euclidean,1,5,5"),
            std::string::npos) << m;
  EXPECT_NE(m.find("occluded,per_coordinate,3,2.88675"), std::string::npos) << m;
  const std::string j = joints_csv(summary());
  EXPECT_NE(j.find("temporal-0-3s,model (tracker),all,overall,all,1,5.72958"), std::string::npos) << j;
  const std::string t = time_since_occlusion_csv(summary());
  EXPECT_NE(t.find(",0.1,0.2,1,5,5"), std::string::npos) << t;
  EXPECT_NE(cdf_csv(summary()).find("marker_cm,1,5"), std::string::npos);
}

TEST(Report, JsonHasEveryFigureWithItsContext) {
  const auto j = nlohmann::json::parse(report_json(summary()));
  EXPECT_EQ(j["results"][0]["seed"], 7);
  EXPECT_EQ(j["results"][0]["model"], "run1");
  EXPECT_EQ(j["results"][0]["dataset"], "ds/manifest.toml");
  EXPECT_NEAR(j["results"][0]["markers"]["occluded"]["euclidean"]["rmse"].get<double>(), 5.0, 1e-9);
  EXPECT_NEAR(j["results"][1]["joints"]["all_frames"]["overall"]["rmse"].get<double>(),
              0.1 * core::kDegPerRad, 1e-9);
  EXPECT_TRUE(j["definitions"].contains("marker_per_coordinate"));
}

TEST(Report, MarkdownPutsThePaperBesideUs) {
  const std::string md = report_markdown(summary(), {"cdf_markers.png"});
  for (const char* s : {"5.55", "3.82", "0.38", "0.15", "12.88", "7.07", "| 5.00 |",
                        "figures/cdf_markers.png", "per-coordinate", "## Scenarios",
                        "| `temporal-0-3s` | each marker on its own, several at once | U(0, 3) s per occlusion |",
                        // What the joint rows compare with: a fused truth of a markers-only take is a fit.
                        "from the markers alone when the sessions have no glove: then a markers-only fit"})
    EXPECT_NE(md.find(s), std::string::npos) << s;
  EXPECT_EQ(md.find("In distribution vs shifted"), std::string::npos);  // no shifted sets
}

}  // namespace
}  // namespace fingertrack::eval
