#include "fingertrack/view/page.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <zlib.h>

#include "fingertrack/core/data_files.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"

namespace fingertrack::view {
namespace fs = std::filesystem;
namespace {

constexpr int16_t kMissing = -32768;

struct Assets {
  std::string three, controls, viewer_js, viewer_css, license;
};

std::string viewer_dir(const PageOptions& o) { return o.viewer_dir.empty() ? core::data_file("viewer") : o.viewer_dir; }

std::string read_asset(const std::string& path, const std::string& hint) {
  FT_CHECK_INPUT(fs::is_regular_file(path), path, "not found", hint);
  std::string text = core::read_text_file(path);
  std::string lower = text;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
  // Inlined into <script> / <style>: a closing tag inside would end the element early.
  FT_CHECK_INPUT(lower.find("</script") == std::string::npos && lower.find("</style") == std::string::npos, path,
                 "holds a closing </script> or </style> tag: cannot be inlined");
  return text;
}

Assets load_assets(const PageOptions& o) {
  const std::string three_hint = " (three.js: install Debian's libjs-three, scripts/setup.sh)";
  const std::string viewer_hint = " (the viewer's files: set FINGERTRACK_DATA_DIR or reinstall)";
  Assets a;
  a.three = read_asset(o.three_dir + "/three.min.js", three_hint);
  a.controls = read_asset(o.three_dir + "/examples/js/controls/OrbitControls.js", three_hint);
  const std::string v = viewer_dir(o);
  a.viewer_js = read_asset(v + "/viewer.js", viewer_hint);
  a.viewer_css = read_asset(v + "/viewer.css", viewer_hint);
  a.license = read_asset(v + "/three.LICENSE", viewer_hint);
  return a;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    switch (ch) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += ch;
    }
  }
  return o;
}

// Blobs: each array in its own <script type="application/octet-stream"> element, named in
// the metadata by id, so the page decodes a clip's arrays only when it shows that clip.
// Positions are int16 per frame (row `width`): stored as differences to the previous frame,
// low bytes then high bytes, gzip (smooth motion: about half the size of plain gzip).
class Blobs {
 public:
  explicit Blobs(bool compress) : compress_(compress) {}
  std::string add_i16(const std::vector<int16_t>& v, int width) {
    if (!compress_ || width <= 0) return put(v.data(), v.size() * 2, "raw", 0);
    const std::vector<uint8_t> z = gzip(delta_shuffle_i16(v, width));
    return put(z.data(), z.size(), "i16-delta-shuffle-gzip", width);
  }
  // Frames [k C, (k + 1) C) in blob k: the page decodes the chunks it shows, when it shows
  // them, so a long clip opens as fast as a short one.
  nlohmann::json add_chunked_i16(const std::vector<int16_t>& v, int width, int64_t chunk_frames) {
    nlohmann::json ids = nlohmann::json::array();
    const size_t step = std::max<size_t>(1, size_t(chunk_frames) * size_t(width));
    for (size_t a = 0; a < v.size(); a += step)
      ids.push_back(add_i16(std::vector<int16_t>(v.begin() + long(a), v.begin() + long(std::min(v.size(), a + step))), width));
    return ids;
  }
  template <typename T>
  std::string add(const std::vector<T>& v) {
    if (!compress_) return put(v.data(), v.size() * sizeof(T), "raw", 0);
    const std::vector<uint8_t> z = gzip(std::vector<uint8_t>(reinterpret_cast<const uint8_t*>(v.data()),
                                                             reinterpret_cast<const uint8_t*>(v.data()) + v.size() * sizeof(T)));
    return put(z.data(), z.size(), "gzip", 0);
  }
  const std::string& html() const { return html_; }
  int64_t bytes() const { return bytes_; }

 private:
  std::string put(const void* data, size_t n, const char* encoding, int width) {
    const std::string id = "ft-b" + std::to_string(n_++);
    const std::string b64 = base64_encode(data, n);
    bytes_ += int64_t(b64.size());
    html_ += "<script type=\"application/octet-stream\" id=\"" + id + "\" data-enc=\"" + encoding + "\" data-width=\"" +
             std::to_string(width) + "\">" + b64 + "</script>\n";
    return id;
  }
  bool compress_;
  int n_ = 0;
  int64_t bytes_ = 0;
  std::string html_;
};

std::vector<int16_t> quaternions(const std::vector<float>& X_WH) {
  std::vector<int16_t> q(X_WH.size() / 7 * 4, kMissing);
  for (size_t t = 0; t < X_WH.size() / 7; ++t) {
    const float* x = &X_WH[t * 7 + 3];
    if (!std::isfinite(x[0])) continue;
    for (int k = 0; k < 4; ++k) q[t * 4 + k] = int16_t(std::lround(std::clamp(double(x[k]), -1.0, 1.0) * 32767.0));
  }
  return q;
}

std::vector<float> positions(const std::vector<float>& X_WH) {
  std::vector<float> p(X_WH.size() / 7 * 3);
  for (size_t t = 0; t < X_WH.size() / 7; ++t) std::copy_n(&X_WH[t * 7], 3, &p[t * 3]);
  return p;
}

nlohmann::json clip_json(const ViewClip& c, Blobs* blobs, int64_t chunk) {
  c.check();
  nlohmann::json j;
  j["name"] = c.name;
  j["description"] = c.description;
  j["anchor"] = c.anchor;
  j["source_fps"] = c.source_fps;
  j["stride"] = c.stride;
  j["fps"] = c.source_fps / c.stride;
  j["first_source_frame"] = c.first_source_frame;
  j["up"] = c.up_axis;
  j["frames"] = c.num_frames();
  j["chunk_frames"] = chunk;
  const double t0 = c.time.empty() ? 0.0 : c.time.front();
  std::vector<float> time(c.time.size());
  for (size_t i = 0; i < time.size(); ++i) time[i] = float(c.time[i] - t0);
  j["time0"] = t0;
  j["time"] = blobs->add(time);

  std::vector<const std::vector<float>*> pos = {&c.p_W, &c.filled_p_W};
  std::vector<std::vector<float>> wrist_p;
  for (const auto& s : c.sources) {
    pos.push_back(&s.joints_p_W);
    wrist_p.push_back(positions(s.X_WH));
  }
  for (const auto& w : wrist_p) pos.push_back(&w);
  const Quantizer grid = Quantizer::fit(pos);
  j["grid"] = {{"origin", {grid.origin[0], grid.origin[1], grid.origin[2]}}, {"scale", grid.scale}};
  const int M3 = 3 * c.num_markers();
  j["markers"] = {{"names", c.marker_names},
                  {"p", blobs->add_chunked_i16(grid.encode(c.p_W), M3, chunk)},
                  {"flags", blobs->add(c.marker_flags)},
                  {"filled", c.filled_p_W.empty() ? nlohmann::json() : blobs->add_chunked_i16(grid.encode(c.filled_p_W), M3, chunk)}};
  j["bones"] = {{"names", c.bone_names}, {"parent", c.bone_parent}};
  j["sources"] = nlohmann::json::array();
  for (size_t i = 0; i < c.sources.size(); ++i) {
    const SkeletonSource& s = c.sources[i];
    j["sources"].push_back(
        {{"name", s.name},
         {"kind", s.kind},
         {"joints", s.joints_p_W.empty() ? nlohmann::json() : blobs->add_chunked_i16(grid.encode(s.joints_p_W), 3 * c.num_bones(), chunk)},
         {"wrist_p", blobs->add_chunked_i16(grid.encode(wrist_p[i]), 3, chunk)},
         {"wrist_q", blobs->add_chunked_i16(quaternions(s.X_WH), 4, chunk)}});
  }
  j["series"] = nlohmann::json::array();
  for (const ErrorSeries& e : c.series)
    j["series"].push_back({{"name", e.name}, {"unit", e.unit}, {"source", e.source}, {"values", blobs->add(e.values)}});
  j["default_series"] = c.default_series;
  j["first_frame"] = c.first_frame;
  j["notes"] = c.notes;
  return j;
}

}  // namespace

std::string base64_encode(const void* data, size_t n) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* p = static_cast<const uint8_t*>(data);
  std::string o;
  o.reserve((n + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < n; i += 3) {
    const uint32_t v = uint32_t(p[i]) << 16 | uint32_t(p[i + 1]) << 8 | p[i + 2];
    o += k[v >> 18];
    o += k[(v >> 12) & 63];
    o += k[(v >> 6) & 63];
    o += k[v & 63];
  }
  if (i < n) {
    const uint32_t v = uint32_t(p[i]) << 16 | (i + 1 < n ? uint32_t(p[i + 1]) << 8 : 0);
    o += k[v >> 18];
    o += k[(v >> 12) & 63];
    o += i + 1 < n ? k[(v >> 6) & 63] : '=';
    o += '=';
  }
  return o;
}

std::vector<uint8_t> base64_decode(const std::string& s) {
  auto val = [](char ch) -> int {
    if (ch >= 'A' && ch <= 'Z') return ch - 'A';
    if (ch >= 'a' && ch <= 'z') return ch - 'a' + 26;
    if (ch >= '0' && ch <= '9') return ch - '0' + 52;
    if (ch == '+') return 62;
    if (ch == '/') return 63;
    return -1;
  };
  FT_CHECK_INPUT(s.size() % 4 == 0, "base64", "length ", s.size(), " is not a multiple of 4");
  std::vector<uint8_t> o;
  o.reserve(s.size() / 4 * 3);
  for (size_t i = 0; i < s.size(); i += 4) {
    int v[4];
    int pad = 0;
    for (int k = 0; k < 4; ++k) {
      const bool last = i + 4 == s.size();
      if (last && k >= 2 && s[i + k] == '=') {
        v[k] = 0;
        ++pad;
        continue;
      }
      FT_CHECK_INPUT(pad == 0, "base64", "character after padding at ", i + k);
      v[k] = val(s[i + k]);
      FT_CHECK_INPUT(v[k] >= 0, "base64", "invalid character at ", i + k);
    }
    const uint32_t x = uint32_t(v[0]) << 18 | uint32_t(v[1]) << 12 | uint32_t(v[2]) << 6 | uint32_t(v[3]);
    o.push_back(uint8_t(x >> 16));
    if (pad < 2) o.push_back(uint8_t(x >> 8));
    if (pad < 1) o.push_back(uint8_t(x));
  }
  return o;
}

Quantizer Quantizer::fit(const std::vector<const std::vector<float>*>& arrays) {
  // The grid spans the 0.5 - 99.5 % range of each axis plus 0.5 m: a few far outliers (ghost
  // markers metres away) neither coarsen the grid nor stay on it (they are left out as NaN).
  Quantizer q;
  size_t total = 0;
  for (const auto* a : arrays) total += a->size() / 3;
  const size_t step = std::max<size_t>(1, total / 300000);
  std::vector<float> axis[3];
  size_t seen = 0;
  for (const auto* a : arrays)
    for (size_t i = 0; i + 2 < a->size(); i += 3, ++seen) {
      if (seen % step != 0 || !std::isfinite((*a)[i]) || !std::isfinite((*a)[i + 1]) || !std::isfinite((*a)[i + 2])) continue;
      for (int k = 0; k < 3; ++k) axis[k].push_back((*a)[i + size_t(k)]);
    }
  if (axis[0].empty()) return q;
  double half = 0.0;
  for (int k = 0; k < 3; ++k) {
    auto& v = axis[k];
    const size_t lo = v.size() / 200, hi = v.size() - 1 - v.size() / 200;
    std::nth_element(v.begin(), v.begin() + long(lo), v.end());
    const double a = v[lo];
    std::nth_element(v.begin(), v.begin() + long(hi), v.end());
    const double b = v[hi];
    q.origin[k] = 0.5 * (a + b);
    half = std::max(half, 0.5 * (b - a) + 0.5);
  }
  q.scale = std::max(1e-4, half / 32767.0);
  return q;
}

std::vector<int16_t> Quantizer::encode(const std::vector<float>& xyz) const {
  std::vector<int16_t> o(xyz.size(), kMissing);
  for (size_t i = 0; i + 2 < xyz.size(); i += 3) {
    long v[3];
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      const double x = (double(xyz[i + size_t(k)]) - origin[k]) / scale;
      ok = ok && std::isfinite(x) && std::abs(x) <= 32767.0;
      v[k] = ok ? std::lround(x) : 0;
    }
    if (!ok) continue;
    for (int k = 0; k < 3; ++k) o[i + size_t(k)] = int16_t(v[k]);
  }
  return o;
}

std::vector<uint8_t> gzip(const std::vector<uint8_t>& in) {
  z_stream z{};
  FT_ASSERT(deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) == Z_OK, "deflateInit2");
  std::vector<uint8_t> out(deflateBound(&z, uLong(in.size())) + 32);
  z.next_in = const_cast<Bytef*>(in.data());
  z.avail_in = uInt(in.size());
  z.next_out = out.data();
  z.avail_out = uInt(out.size());
  const int rc = deflate(&z, Z_FINISH);
  deflateEnd(&z);
  FT_ASSERT(rc == Z_STREAM_END, "deflate: ", rc);
  out.resize(z.total_out);
  return out;
}

std::vector<uint8_t> gunzip(const std::vector<uint8_t>& in) {
  z_stream z{};
  FT_ASSERT(inflateInit2(&z, 15 + 16) == Z_OK, "inflateInit2");
  std::vector<uint8_t> out;
  uint8_t buf[1 << 16];
  z.next_in = const_cast<Bytef*>(in.data());
  z.avail_in = uInt(in.size());
  int rc = Z_OK;
  while (rc == Z_OK) {
    z.next_out = buf;
    z.avail_out = sizeof buf;
    rc = inflate(&z, Z_NO_FLUSH);
    out.insert(out.end(), buf, buf + (sizeof buf - z.avail_out));
    if (rc == Z_BUF_ERROR && z.avail_in == 0) break;
  }
  inflateEnd(&z);
  FT_CHECK_INPUT(rc == Z_STREAM_END, "gzip data", "damaged or truncated (zlib ", rc, ")");
  return out;
}

std::vector<uint8_t> delta_shuffle_i16(const std::vector<int16_t>& v, int width) {
  FT_ASSERT(width > 0 && v.size() % size_t(width) == 0, "rows of ", width, " in ", v.size());
  const size_t n = v.size();
  std::vector<uint8_t> out(2 * n);
  for (size_t i = 0; i < n; ++i) {
    const uint16_t d = uint16_t(uint16_t(v[i]) - (i >= size_t(width) ? uint16_t(v[i - size_t(width)]) : uint16_t(0)));
    out[i] = uint8_t(d & 0xff);
    out[n + i] = uint8_t(d >> 8);
  }
  return out;
}

std::vector<int16_t> undelta_shuffle_i16(const std::vector<uint8_t>& b, int width) {
  FT_CHECK_INPUT(width > 0 && b.size() % (2 * size_t(width)) == 0, "int16 data", b.size(), " bytes are not rows of ", width);
  const size_t n = b.size() / 2;
  std::vector<int16_t> v(n);
  for (size_t i = 0; i < n; ++i) {
    const uint16_t d = uint16_t(b[i] | (b[n + i] << 8));
    v[i] = int16_t(uint16_t(d + (i >= size_t(width) ? uint16_t(v[i - size_t(width)]) : uint16_t(0))));
  }
  return v;
}

void check_page_assets(const PageOptions& options) { load_assets(options); }

std::string page_html(const ViewPage& page, const PageOptions& options, int64_t* data_bytes) {
  FT_ASSERT(!page.clips.empty(), "a view page needs a clip");
  const Assets a = load_assets(options);
  Blobs blobs(options.compress);
  nlohmann::json meta;
  meta["format"] = "fingertrack-view";
  meta["version"] = 1;
  meta["title"] = page.title;
  meta["created_by"] = page.created_by;
  meta["notes"] = page.notes;
  meta["first_clip"] = page.first_clip;
  meta["clips"] = nlohmann::json::array();
  FT_ASSERT(options.chunk_frames >= 1, "chunk_frames ", options.chunk_frames);
  for (const ViewClip& c : page.clips) meta["clips"].push_back(clip_json(c, &blobs, options.chunk_frames));
  // '<' only occurs inside JSON strings; escaped, no name can close the <script> element.
  std::string meta_text;
  for (char ch : meta.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)) {
    if (ch == '<')
      meta_text += "\\u003c";
    else
      meta_text += ch;
  }
  if (data_bytes) *data_bytes = blobs.bytes();
  std::string h;
  h.reserve(size_t(blobs.bytes()) + a.three.size() + 200000);
  h += "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" + html_escape(page.title) +
       "</title>\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
       "<meta name=\"generator\" content=\"" + html_escape(page.created_by) + "\">\n<style>\n" + a.viewer_css +
       "\n</style>\n</head>\n<body>\n"
       "<div id=\"ft-app\"><p id=\"ft-loading\">Loading the view&hellip;</p></div>\n"
       "<noscript><p>This page needs JavaScript (it runs offline, from this file alone).</p></noscript>\n"
       "<script type=\"text/plain\" id=\"ft-licenses\">\n" + a.license + "\n</script>\n";
  h += "<script type=\"application/json\" id=\"ft-meta\">" + meta_text + "</script>\n";
  h += blobs.html();
  h += "<script>\n/*! three.js r111 (Debian libjs-three), MIT license: see the ft-licenses element */\n" + a.three + "\n</script>\n";
  h += "<script>\n" + a.controls + "\n</script>\n";
  h += "<script>\n" + a.viewer_js + "\n</script>\n</body>\n</html>\n";
  return h;
}

PageSummary write_page(const std::string& path, const ViewPage& page, const PageOptions& options) {
  PageSummary s;
  const std::string html = page_html(page, options, &s.data_bytes);
  core::write_text_file_atomic(path, html);
  s.bytes = int64_t(html.size());
  for (const ViewClip& c : page.clips) {
    s.frames += c.num_frames();
    if (c.num_frames() > 0) s.minutes += (c.time.back() - c.time.front() + c.stride / c.source_fps) / 60.0;
  }
  return s;
}

}  // namespace fingertrack::view
