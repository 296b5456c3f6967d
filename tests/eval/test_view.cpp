// eval/view.h: `evaluate --view` (the worst windows of each scenario) and `view REPORT_DIR`.
#include "fingertrack/eval/view.h"

#include <gmock/gmock.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>

#include "browser_check.h"
#include "eval_test_data.h"
#include "fingertrack/core/files.h"

namespace fingertrack::eval {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;
namespace fs = std::filesystem;

nlohmann::json page_meta(const std::string& html_path) {
  const std::string h = core::read_text_file(html_path);
  std::smatch m;
  EXPECT_TRUE(std::regex_search(h, m, std::regex("<script type=\"application/json\" id=\"ft-meta\">([^<]*)</script>")));
  return nlohmann::json::parse(m[1].str());
}

// The bytes of a data element of the page (view/page.h encodings).
std::vector<uint8_t> page_blob(const std::string& html_path, const std::string& id) {
  const std::string h = core::read_text_file(html_path);
  std::smatch m;
  EXPECT_TRUE(std::regex_search(h, m, std::regex("id=\"" + id + "\" data-enc=\"gzip\" data-width=\"0\">([^<]*)<")));
  return view::gunzip(view::base64_decode(m[1].str()));
}

class EvaluateView : public ::testing::Test {
 protected:
  void SetUp() override {
    io::Session train = testdata::make_session("S1_01", "S1", 600, 60.0, 0.3);
    io::Session test = testdata::make_session(
        "S2_01", "S2", 900, 60.0, [](int64_t t, int m) { return m == 4 && t >= 100 && t < 160; }, 1.1);
    manifest_ = testdata::write_dataset(dir_.path(), {train, test}, {"train", "test"});
  }
  EvaluateOptions options(const std::string& out) const {
    EvaluateOptions o;
    o.model = fingertrack::testing::shared_data("pavllo2018");
    o.dataset = manifest_;
    o.out_dir = out;
    o.quiet = true;
    o.ik = false;
    o.figures = false;
    o.reference_dir.clear();
    o.scenarios = {"none", "temporal-0-3s"};
    o.view = true;
    return o;
  }
  fingertrack::testing::TempDir dir_;
  std::string manifest_;
};

TEST_F(EvaluateView, WorstWindowsBesideTheReport) {
  fingertrack::testing::TempDir out;
  const std::string report = out.path() + "/report";
  const EvaluationSummary s = run_evaluation(options(report));
  EXPECT_NE(std::find(s.files.begin(), s.files.end(), "view.html"), s.files.end());
  ASSERT_FALSE(s.notes.empty());
  EXPECT_THAT(s.notes.front(), StartsWith("[view.html](view.html): the worst 4 s windows"));
  EXPECT_THAT(s.notes.front(), HasSubstr("opens on temporal-0-3s: worst markers"));
  EXPECT_THAT(core::read_text_file(report + "/report.md"), HasSubstr("[view.html](view.html)"));

  const nlohmann::json meta = page_meta(report + "/view.html");
  std::vector<std::string> names;
  for (const auto& c : meta["clips"]) names.push_back(c["name"]);
  // 'none' hides nothing: its joint window only; temporal-0-3s: both.
  ASSERT_EQ(names.size(), 3u);
  EXPECT_THAT(names[0], StartsWith("none: worst joints (S2_01, "));
  EXPECT_THAT(names[1], StartsWith("temporal-0-3s: worst markers (S2_01, "));
  EXPECT_THAT(names[2], StartsWith("temporal-0-3s: worst joints (S2_01, "));
  EXPECT_EQ(meta["first_clip"], 1);
  const nlohmann::json& c = meta["clips"][1];
  EXPECT_EQ(c["frames"], 240);  // 4 s at 60 Hz
  EXPECT_EQ(c["anchor"], "temporal-0-3s/markers");
  EXPECT_THAT(c["description"].get<std::string>(), HasSubstr("hidden-marker RMSE"));
  // The markers the scenario hid are marked, and the clip opens on a frame that has some.
  const std::vector<uint8_t> flags = page_blob(report + "/view.html", c["markers"]["flags"]);
  const int M = int(c["markers"]["names"].size());
  ASSERT_EQ(flags.size(), size_t(240 * M));
  int hidden = 0, at_first = 0;
  for (size_t i = 0; i < flags.size(); ++i) {
    hidden += (flags[i] & view::kHiddenTruth) != 0;
    if (int64_t(i) / M == c["first_frame"].get<int64_t>()) at_first += (flags[i] & view::kHiddenTruth) != 0;
  }
  EXPECT_GT(hidden, 100);
  EXPECT_GT(at_first, 0);
  std::vector<std::string> sources;
  for (const auto& x : c["sources"]) sources.push_back(x["name"]);
  EXPECT_EQ(sources, (std::vector<std::string>{"truth", "predicted"}));

  // `fingertrack view REPORT_DIR` re-runs the report's model on the same masks: same windows.
  ViewOptions vo;
  vo.inputs = {report};
  vo.out = out.path() + "/again.html";
  vo.scenarios = {"temporal-0-3s"};
  const ViewSummary again = make_view(vo);
  ASSERT_EQ(again.clips.size(), 2u);
  EXPECT_EQ(again.clips[0], names[1]);
  EXPECT_EQ(again.clips[1], names[2]);
  EXPECT_EQ(page_meta(vo.out)["clips"][0]["description"], c["description"]);

  if (!fingertrack::testing::have_chromium()) GTEST_SKIP() << "chromium not found: the page is not opened";
  fingertrack::testing::PageCheckOptions po;
  po.eval = {"window.fingertrackView.clip",
             "(() => { const v = window.fingertrackView; return " + c["markers"]["names"].dump() +
                 ".map(n => v.markerStyle(n).recorded).filter(s => s === 'hidden').length; })()"};
  const nlohmann::json r = fingertrack::testing::check_page(report + "/view.html", po);
  fingertrack::testing::expect_healthy(r);
  EXPECT_TRUE(r["view_error"].is_null()) << r.dump();
  EXPECT_EQ(r["eval"][0], 1);
  EXPECT_GT(r["eval"][1].get<int>(), 0) << "no hidden marker drawn on the opening frame";
}

TEST_F(EvaluateView, AReportWhoseDataIsGoneIsOneLine) {
  fingertrack::testing::TempDir out;
  const std::string report = out.path() + "/report";
  EvaluateOptions o = options(report);
  o.view = false;
  o.scenarios = {"temporal-0-3s"};
  run_evaluation(o);
  EXPECT_FALSE(fs::exists(report + "/view.html"));
  ViewOptions vo;
  vo.inputs = {report};
  vo.out = out.path() + "/v.html";
  fs::remove(dir_.path() + "/S2_01.h5");
  const std::string e = fingertrack::testing::error_of([&] { make_view(vo); });
  EXPECT_THAT(e, HasSubstr("S2_01.h5"));
  EXPECT_FALSE(fs::exists(vo.out));
  core::write_text_file_atomic(report + "/report.json", "{ not json");
  EXPECT_THAT(fingertrack::testing::error_of([&] { make_view(vo); }), HasSubstr("not a readable report"));
}

}  // namespace
}  // namespace fingertrack::eval
