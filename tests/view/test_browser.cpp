// The page in a real browser (headless Chromium): no console errors, the expected scene,
// the timeline moving the hand by what the data says, a screenshot close to the stored
// reference, and damaged or partial input shown as what it has. Skipped (saying why) when
// Debian's chromium is not installed. FT_UPDATE_VIEW_REFERENCE=1 rewrites the reference.
#include <gmock/gmock.h>

#include <cstdlib>
#include <filesystem>

#include "browser_check.h"
#include "fingertrack/core/files.h"
#include "fingertrack/view/page.h"
#include "view_fixture.h"

namespace fingertrack {
namespace {

using ::testing::HasSubstr;
using nlohmann::json;
namespace fs = std::filesystem;

const char* kView = "window.fingertrackView";

testing::PageCheckOptions evals(std::vector<std::string> e) {
  testing::PageCheckOptions o;
  o.eval = std::move(e);
  return o;
}

std::string write(const testing::TempDir& dir, const std::string& name, const io::Session& base, const io::Session* pred,
                  view::ViewClip* clip_out = nullptr) {
  view::ViewPage page;
  page.title = name;
  page.clips.push_back(view::clip_from_session(base, pred, name));
  if (clip_out) *clip_out = page.clips.front();
  const std::string path = dir.file(name + ".html");
  view::PageOptions po;
  po.chunk_frames = 100;  // several chunks: stepping crosses from one to the next
  view::write_page(path, page, po);
  return path;
}

TEST(ViewBrowser, SessionWithPredictions) {
  FT_REQUIRE_CHROMIUM();
  testing::TempDir dir;
  const io::Session s = testing::demo_session();
  const io::Session p = testing::demo_prediction(s);
  view::ViewClip clip;
  const std::string html = write(dir, "demo", s, &p, &clip);
  const int B = clip.num_bones(), M = clip.num_markers();
  testing::PageCheckOptions o;
  const std::string v = kView;
  o.eval = {v + ".counts()", v + ".sources()",
            "(async () => { const v = " + v + "; await v.setFrame(99); const a = v.jointPosition('truth', 'index_tip'); "
            "await v.step(1); return {a: a, b: v.jointPosition('truth', 'index_tip'), frame: v.frame}; })()",
            "(async () => { const v = " + v + "; await v.setFrame(121); return [v.markerStyle('LINF'), v.markerStyle('LEHAR')]; })()",
            "(async () => { const v = " + v + "; await v.setFrame(60); return v.markerStyle('LMIF'); })()",
            // A click in the middle of the error plot jumps to the middle frame; play moves on.
            "(async () => { const v = " + v + ", cv = document.getElementById('ft-plot'), r = cv.getBoundingClientRect(); "
            "cv.dispatchEvent(new MouseEvent('mousedown', {clientX: r.left + 90 + 0.5 * (r.width - 90), clientY: r.top + 20, "
            "bubbles: true})); await new Promise(d => setTimeout(d, 100)); const clicked = v.frame; await v.setFrame(0); "
            "v.play(); await new Promise(d => setTimeout(d, 600)); v.pause(); return [clicked, v.frame]; })()",
            // The screenshot: frame 30, the 3D view without its overlays.
            "(async () => { await " + v + ".setFrame(30); for (const id of ['ft-legend', 'ft-opts', 'ft-info']) "
            "document.getElementById(id).style.visibility = 'hidden'; return new Promise(r => requestAnimationFrame(() => "
            "requestAnimationFrame(() => r(" + v + ".frame)))); })()"};
  o.screenshot = dir.file("stage.png");
  o.element = "ft-stage";
  const std::string reference = testing::source_dir() + "/tests/view/data/view_reference.png";
  const bool update = std::getenv("FT_UPDATE_VIEW_REFERENCE") != nullptr;
  if (!update) o.reference = reference;
  const json r = testing::check_page(html, o);
  testing::expect_healthy(r);
  EXPECT_TRUE(r["view_error"].is_null()) << r.dump();
  ASSERT_EQ(r["eval"].size(), o.eval.size()) << r.dump();

  // Every marker drawn twice (recorded, filled), every source's bones, joints, wrist frame.
  const json& n = r["eval"][0];
  EXPECT_EQ(n["markers"], M);
  EXPECT_EQ(n["filled"], M);
  EXPECT_EQ(n["bones"], 4 * (B - 1));
  EXPECT_EQ(n["joints"], 4 * B);
  EXPECT_EQ(n["wrist_frames"], 4);
  EXPECT_EQ(r["eval"][1], json({"truth", "fused", "glove-only", "predicted"}));

  // One step of the timeline (into the next data chunk) moves the index fingertip as the C++
  // kinematics say.
  const json& step = r["eval"][2];
  EXPECT_EQ(step["frame"], 100);
  const int tip = clip.bone_index("index_tip");
  const float* p0 = &clip.sources[0].joints_p_W[(size_t(99) * B + tip) * 3];
  const float* p1 = &clip.sources[0].joints_p_W[(size_t(100) * B + tip) * 3];
  double moved = 0, expected = 0;
  for (int k = 0; k < 3; ++k) {
    const double a = step["a"][k].get<double>(), b = step["b"][k].get<double>();
    EXPECT_NEAR(a, p0[k], 1e-4);  // the page's grid is 0.1 mm
    EXPECT_NEAR(b - a, p1[k] - p0[k], 1.5e-4) << k;
    moved += (b - a) * (b - a);
    expected += double(p1[k] - p0[k]) * (p1[k] - p0[k]);
  }
  EXPECT_GT(std::sqrt(expected), 1e-3);  // the fingertip does move
  EXPECT_NEAR(std::sqrt(moved), std::sqrt(expected), 1.5e-4);

  // Markers in their styles: hidden from the model beside the estimate; not recorded, filled.
  EXPECT_EQ(r["eval"][3][0], json({{"recorded", "hidden"}, {"filled", true}}));
  EXPECT_EQ(r["eval"][3][1], json({{"recorded", "seen"}, {"filled", false}}));
  EXPECT_EQ(r["eval"][4], json({{"recorded", "none"}, {"filled", true}}));

  EXPECT_NEAR(r["eval"][5][0].get<double>(), 120, 1) << r["eval"][5];
  EXPECT_GT(r["eval"][5][1].get<int>(), 0) << "play did not move the timeline";

  // The 3D view is drawn (not blank) and matches the stored reference.
  ASSERT_TRUE(fs::exists(o.screenshot));
  EXPECT_GT(r.value("colours", 0), 50) << "the screenshot looks blank";
  if (update) {
    fs::create_directories(fs::path(reference).parent_path());
    fs::copy_file(o.screenshot, reference, fs::copy_options::overwrite_existing);
    GTEST_SKIP() << "reference rewritten: " << reference;
  }
  ASSERT_TRUE(r.contains("compare")) << r.dump();
  EXPECT_LT(r["compare"].value("differing_fraction", 1.0), 0.01)
      << r["compare"].dump() << "; screenshot " << o.screenshot << " (kept: FT_KEEP_VIEW_SHOT)";
  if (std::getenv("FT_KEEP_VIEW_SHOT")) fs::copy_file(o.screenshot, "view_shot.png", fs::copy_options::overwrite_existing);
}

TEST(ViewBrowser, PartialInputShowsWhatItHas) {
  FT_REQUIRE_CHROMIUM();
  testing::TempDir dir;
  const std::string v = kView;
  {  // markers only: no truth, no fusion, no glove
    const json r = testing::check_page(write(dir, "bare", testing::demo_session(120, false, false, false), nullptr),
                                       evals({v + ".counts()", v + ".frames"}));
    testing::expect_healthy(r);
    EXPECT_TRUE(r["view_error"].is_null());
    EXPECT_EQ(r["eval"][0], json({{"markers", 9}, {"filled", 0}, {"bones", 0}, {"joints", 0}, {"wrist_frames", 0}}));
    EXPECT_EQ(r["eval"][1], 120);
  }
  {  // a marker-only model's output: filled markers and its wrist frame, no predicted skeleton
    const io::Session s = testing::demo_session(120);
    const io::Session p = testing::demo_prediction(s, true);
    const json r = testing::check_page(write(dir, "markeronly", s, &p), evals({v + ".counts()", v + ".sources()"}));
    testing::expect_healthy(r);
    EXPECT_EQ(r["eval"][0]["wrist_frames"], 4);
    EXPECT_EQ(r["eval"][0]["filled"], 9);
    EXPECT_EQ(r["eval"][0]["bones"], 3 * (testing::reference_hand().num_bones() - 1));
  }
}

TEST(ViewBrowser, DamagedPageOrNoWebGlIsAOneLineMessage) {
  FT_REQUIRE_CHROMIUM();
  testing::TempDir dir;
  const std::string html = write(dir, "demo", testing::demo_session(120), nullptr);
  const std::string v = kView;
  {  // no WebGL: the timeline and plots still work
    testing::PageCheckOptions o;
    o.no_webgl = true;
    o.eval = {v + ".frames", "(async () => { await " + v + ".setFrame(7); return document.getElementById('ft-time').textContent; })()"};
    const json r = testing::check_page(html, o);
    EXPECT_TRUE(r.value("ready", false)) << r.dump();
    EXPECT_TRUE(r["problems"].empty()) << r.dump();
    EXPECT_THAT(r["view_error"].get<std::string>(), HasSubstr("WebGL"));
    EXPECT_EQ(r["eval"][0], 120);
    EXPECT_THAT(r["eval"][1].get<std::string>(), HasSubstr("frame 8 / 120"));
  }
  {  // a damaged data element (a file cut or edited): a message on the page, no exception
    std::string text = core::read_text_file(html);
    const size_t at = text.find("data-enc=\"i16-delta-shuffle-gzip\"");
    ASSERT_NE(at, std::string::npos);
    const size_t open = text.find('>', at) + 1;
    text.replace(open, 40, std::string(40, 'A'));
    const std::string damaged = dir.file("damaged.html");
    core::write_text_file_atomic(damaged, text);
    const json r = testing::check_page(damaged);
    EXPECT_TRUE(r.value("ready", false)) << r.dump();
    EXPECT_TRUE(r["problems"].empty()) << r.dump();
    ASSERT_TRUE(r["view_error"].is_string()) << r.dump();
    EXPECT_THAT(r["view_error"].get<std::string>(), HasSubstr("fingertrack view: "));
    EXPECT_EQ(r["view_error"].get<std::string>().find('\n'), std::string::npos);
  }
}

}  // namespace
}  // namespace fingertrack
