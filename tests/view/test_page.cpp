// view/page.h: the self-contained HTML page and its encodings.
#include "fingertrack/view/page.h"

#include <gmock/gmock.h>

#include <nlohmann/json.hpp>
#include <regex>

#include "fingertrack/core/files.h"
#include "view_fixture.h"

namespace fingertrack {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

size_t count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(ViewPage, Base64RoundTrip) {
  for (size_t n : {0, 1, 2, 3, 4, 5, 1000}) {
    std::vector<uint8_t> b(n);
    for (size_t i = 0; i < n; ++i) b[i] = uint8_t(i * 37 + 11);
    const std::string e = view::base64_encode(b.data(), n);
    EXPECT_EQ(e.size(), (n + 2) / 3 * 4);
    EXPECT_EQ(view::base64_decode(e), b) << n;
  }
  EXPECT_EQ(view::base64_encode("Man", 3), "TWFu");
  EXPECT_EQ(view::base64_encode("Ma", 2), "TWE=");
  EXPECT_THAT(testing::error_of([] { view::base64_decode("TWE"); }), HasSubstr("multiple of 4"));
  EXPECT_THAT(testing::error_of([] { view::base64_decode("T!E="); }), HasSubstr("invalid character"));
}

TEST(ViewPage, PositionEncodingRoundTrip) {
  std::vector<int16_t> v;
  for (int t = 0; t < 50; ++t)
    for (int k = 0; k < 6; ++k) v.push_back(int16_t(t == 7 && k == 2 ? -32768 : 1000 * k - 20 * t + (t * k) % 7));
  const std::vector<uint8_t> packed = view::gzip(view::delta_shuffle_i16(v, 6));
  EXPECT_EQ(view::undelta_shuffle_i16(view::gunzip(packed), 6), v);
  std::vector<uint8_t> broken = packed;
  broken.resize(broken.size() / 2);
  EXPECT_THAT(testing::error_of([&] { view::gunzip(broken); }), HasSubstr("damaged or truncated"));

  // A hand's worth of points around (1, 2, 0.5), one unknown, one ghost a kilometre away.
  std::vector<float> xyz;
  for (int i = 0; i < 1000; ++i)
    for (int k = 0; k < 3; ++k) xyz.push_back(float(1.0 + k - 0.5 * (k == 2) + 0.1 * std::sin(0.1 * i + k)));
  xyz.insert(xyz.end(), {NAN, NAN, NAN, 1000.f, 2.f, 0.5f});
  const view::Quantizer q = view::Quantizer::fit({&xyz});
  EXPECT_NEAR(q.scale, 1e-4, 1e-12);  // the bulk spans a few decimetres: the finest grid
  const std::vector<int16_t> e = q.encode(xyz);
  for (size_t i = 0; i < 3000; ++i) EXPECT_NEAR(q.origin[i % 3] + q.scale * e[i], xyz[i], 0.5e-4 + 1e-7);
  EXPECT_EQ(e[3000], -32768);  // unknown
  EXPECT_EQ(e[3003], -32768);  // far off the grid
}

TEST(ViewPage, SelfContainedAndEscaped) {
  view::ViewPage page;
  page.title = "S1 <demo>";
  view::ViewClip c = view::clip_from_session(testing::demo_session(60), nullptr, "demo");
  c.marker_names[0] = "LEHAR</script><script>alert(1)</script>";  // names come from files
  page.clips.push_back(c);
  const std::string h = view::page_html(page);
  EXPECT_THAT(h, HasSubstr("<title>S1 &lt;demo&gt;</title>"));
  EXPECT_THAT(h, HasSubstr("Permission is hereby granted"));  // three.js's license
  EXPECT_THAT(h, HasSubstr("OrbitControls"));
  EXPECT_THAT(h, HasSubstr("window.fingertrackView"));
  EXPECT_THAT(h, Not(HasSubstr("alert(1)</script>")));
  EXPECT_THAT(h, Not(HasSubstr("src=\"http")));
  EXPECT_EQ(count(h, "<script"), count(h, "</script>"));
  const std::smatch m = [&] {
    std::smatch r;
    std::regex_search(h, r, std::regex("<script type=\"application/json\" id=\"ft-meta\">([^<]*)</script>"));
    return r;
  }();
  ASSERT_EQ(m.size(), 2u);
  const nlohmann::json meta = nlohmann::json::parse(m[1].str());
  EXPECT_EQ(meta["format"], "fingertrack-view");
  EXPECT_EQ(meta["clips"][0]["markers"]["names"][0], "LEHAR</script><script>alert(1)</script>");
  EXPECT_EQ(meta["clips"][0]["frames"], 60);
  EXPECT_EQ(meta["clips"][0]["sources"].size(), 3u);
}

TEST(ViewPage, WritesAtomicallyAndSays) {
  testing::TempDir dir;
  view::ViewPage page;
  page.clips.push_back(view::clip_from_session(testing::demo_session(120), nullptr, "demo"));
  const view::PageSummary s = view::write_page(dir.file("v.html"), page);
  EXPECT_EQ(s.frames, 120);
  EXPECT_NEAR(s.minutes, 2.0 / 60.0, 1e-9);
  EXPECT_GT(s.data_bytes, 1000);
  EXPECT_EQ(int64_t(core::read_text_file(dir.file("v.html")).size()), s.bytes);
}

TEST(ViewPage, MissingThreeJsIsOneLine) {
  view::PageOptions o;
  o.three_dir = "/nonexistent/three";
  const std::string e = testing::error_of([&] { view::check_page_assets(o); });
  EXPECT_THAT(e, HasSubstr("/nonexistent/three/three.min.js"));
  EXPECT_THAT(e, HasSubstr("libjs-three"));
  EXPECT_EQ(e.find('\n'), std::string::npos);
}

}  // namespace
}  // namespace fingertrack
