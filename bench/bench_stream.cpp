// End-to-end latency of live streaming on loopback: a sender (this program) sends marker
// frames of two hands as OSC /ft/frame datagrams at a fixed rate to a Listener (the code of
// `track --listen`, run in-process on its own threads), whose result bundles come back to a
// socket of this program. Per frame: packet out of the sender -> result in at the receiver
// (both on this program's steady clock), and the listener's own packet in -> result out.
//
//   bench_stream --model M.pt [--rates 120,1000] [--seconds 5] [--hands 2]
//
// Frames: the hand model's kinematics under a moving pose, one or two fingertips hidden in
// a changing pattern (the tracker's occluded path). Not a Google Benchmark: the figures are
// latency quantiles of a paced stream, not a loop's throughput.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <thread>
#include <vector>

#include "fingertrack/core/data_files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/runtime/tracker.h"
#include "fingertrack/stream/listener.h"
#include "fingertrack/stream/protocol.h"

using namespace fingertrack;

namespace {

int64_t now_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

int udp_socket(int port, int* bound_port) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(uint16_t(port));
  bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  *bound_port = ntohs(a.sin_port);
  return fd;
}

struct Result {
  double rate = 0;
  int hands = 0;
  int64_t sent = 0, received = 0;
  double e2e_p50 = 0, e2e_p99 = 0, e2e_max = 0;
  stream::ListenSummary listen;
};

// Frames t = 0..T-1 of each hand (index t * hands + h), as OSC packets and as frames.
void make_frames(double rate, int T, int hands, std::vector<std::vector<uint8_t>>* packets,
                 std::vector<stream::MarkerFrame>* frames) {
  const hand::HandModel hand = hand::HandModel::load(core::data_file("configs/hand/pavllo2018.toml"));
  const int M = hand.num_markers();
  packets->assign(size_t(T) * size_t(hands), {});
  frames->assign(size_t(T) * size_t(hands), {});
  hand::HandData d = hand.make_data();
  std::vector<double> q(size_t(hand.num_dofs()));
  for (int t = 0; t < T; ++t) {
    const double s = t / rate;
    for (int h = 0; h < hands; ++h) {
      for (int k = 0; k < hand.num_dofs(); ++k) q[size_t(k)] = 0.3 + 0.25 * std::sin(1.3 * s + k + h);
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear() = Eigen::AngleAxisd(0.8 * std::sin(0.5 * s), Eigen::Vector3d(0, 1, 0.3).normalized())
                       .toRotationMatrix();
      X.translation() = Eigen::Vector3d(0.2 * std::sin(s) + 0.4 * h, 1.2, 0.1 * s);
      hand.forward_kinematics(X, q.data(), &d);
      stream::MarkerFrame f;
      f.hand = h;
      f.seq = uint32_t(t);
      f.time_s = s;
      for (int m = 0; m < M; ++m) {
        for (int k = 0; k < 3; ++k) f.p_W.push_back(float(d.p_WM(k, m)));
        f.visible.push_back(1);
      }
      const int phase = t % 50;
      if (phase < 30) f.visible[size_t(3 + (t / 50) % 6)] = 0;
      if (phase >= 10 && phase < 20) f.visible[size_t(3 + (t / 50 + 2) % 6)] = 0;
      stream::encode_frame_osc(f, &(*packets)[size_t(t) * size_t(hands) + size_t(h)]);
      (*frames)[size_t(t) * size_t(hands) + size_t(h)] = f;
    }
  }
}

// The listener's per-frame work without threads and sockets, one hand: decode the OSC
// datagram (liblo), Tracker::update, encode the result bundle (liblo).
void pieces(const std::string& model) {
  std::vector<std::vector<uint8_t>> packets;
  std::vector<stream::MarkerFrame> frames;
  const int T = 4000;
  make_frames(1000, T, 1, &packets, &frames);
  runtime::Tracker tr(model);
  std::array<std::vector<std::string>, stream::kNumHands> names = {tr.bundle().marker_names, {}};
  stream::PacketDecoder dec(names, 1.0);
  stream::ResultEncoder enc(0, tr.bundle().joint_names, tr.bone_names(), tr.bundle().marker_names);
  std::vector<double> d_us, t_us, e_us;
  std::vector<uint8_t> out(4096);
  size_t len = 0;
  stream::MarkerFrame got;
  const stream::PacketDecoder::Sink sink = [&](const stream::MarkerFrame& f) { got = f; };
  for (int t = 0; t < T; ++t) {
    const int64_t a = now_ns();
    dec.decode(packets[size_t(t)].data(), packets[size_t(t)].size(), false, sink);
    const int64_t b = now_ns();
    const runtime::TrackerFrame& r = tr.update(got.time_s, got.p_W.data(), got.visible.data(), int(got.visible.size()));
    const int64_t c = now_ns();
    enc.encode(r, got.seq, &out, &len);
    const int64_t d = now_ns();
    if (t < 200) continue;  // warm-up
    d_us.push_back(double(b - a) * 1e-3);
    t_us.push_back(double(c - b) * 1e-3);
    e_us.push_back(double(d - c) * 1e-3);
  }
  std::printf("per frame, one thread (us, p50 / p99): decode %.1f / %.1f, track %.1f / %.1f, encode %.1f / %.1f "
              "(%zu-byte results)\n",
              quantile(d_us, 0.5), quantile(d_us, 0.99), quantile(t_us, 0.5), quantile(t_us, 0.99),
              quantile(e_us, 0.5), quantile(e_us, 0.99), len);
}

Result run(const std::string& model, double rate, double seconds, int hands) {
  const int T = int(rate * seconds);
  // Packets made before the clock starts: the bench measures the listener, not the encoder.
  std::vector<std::vector<uint8_t>> packets;
  std::vector<stream::MarkerFrame> frames;
  make_frames(rate, T, hands, &packets, &frames);

  int rx_port = 0, tx_port = 0;
  const int rx = udp_socket(0, &rx_port);
  const int tx = udp_socket(0, &tx_port);
  stream::ListenOptions o;
  o.listen_url = "osc.udp://127.0.0.1:0";
  o.send_url = "osc.udp://127.0.0.1:" + std::to_string(rx_port);
  o.model = model;
  if (hands == 2) o.model_right = model;
  o.info_period_s = 0;
  stream::Listener listener(o);
  const std::string url = listener.listen_url();
  sockaddr_in dest{};
  dest.sin_family = AF_INET;
  dest.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  dest.sin_port = htons(uint16_t(std::stoi(url.substr(url.rfind(':') + 1))));

  std::atomic<bool> stop{false};
  stream::ListenSummary summary;
  std::thread lt([&] { summary = listener.run(stop); });

  std::vector<int64_t> sent_ns(packets.size(), 0), recv_ns(packets.size(), 0);
  std::atomic<bool> rx_done{false};
  std::thread receiver([&] {
    std::vector<uint8_t> buf(65536);
    pollfd p{rx, POLLIN, 0};
    while (!rx_done) {
      if (poll(&p, 1, 20) <= 0) continue;
      const ssize_t n = recv(rx, buf.data(), buf.size(), 0);
      const int64_t at = now_ns();
      // Bundle: "#bundle", timetag, size, then /ft/H/frame ,idiiif with seq first.
      if (n < 40 || std::memcmp(buf.data(), "#bundle", 8) != 0) continue;
      const char* path = reinterpret_cast<const char*>(buf.data() + 20);
      if (std::strncmp(path, "/ft/", 4) != 0) continue;
      const int h = std::strncmp(path + 4, "right", 5) == 0 ? 1 : 0;
      const char* end = path + std::strlen(path);
      if (std::strcmp(end - 6, "/frame") != 0) continue;
      const size_t path_len = ((std::strlen(path) + 4) / 4) * 4;
      const uint8_t* args = buf.data() + 20 + path_len + 8;  // ",idiiif\0"
      if (args + 4 > buf.data() + n) continue;
      const uint32_t seq = (uint32_t(args[0]) << 24) | (uint32_t(args[1]) << 16) | (uint32_t(args[2]) << 8) | args[3];
      const size_t i = size_t(seq) * size_t(hands) + size_t(h);
      if (i < recv_ns.size() && recv_ns[i] == 0) recv_ns[i] = at;
    }
  });

  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const int64_t t0 = now_ns() + 10000000;
  for (int t = 0; t < T; ++t) {
    const int64_t due = t0 + int64_t(double(t) / rate * 1e9);
    timespec ts{time_t(due / 1000000000), long(due % 1000000000)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    for (int h = 0; h < hands; ++h) {
      const size_t i = size_t(t) * size_t(hands) + size_t(h);
      sent_ns[i] = now_ns();
      sendto(tx, packets[i].data(), packets[i].size(), 0, reinterpret_cast<sockaddr*>(&dest), sizeof dest);
    }
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  stop = true;
  lt.join();
  rx_done = true;
  receiver.join();
  close(rx);
  close(tx);

  Result r;
  r.rate = rate;
  r.hands = hands;
  r.sent = int64_t(packets.size());
  std::vector<double> e2e;
  for (size_t i = 0; i < packets.size(); ++i)
    if (recv_ns[i] > 0) e2e.push_back(double(recv_ns[i] - sent_ns[i]) * 1e-3);
  r.received = int64_t(e2e.size());
  r.e2e_p50 = quantile(e2e, 0.5);
  r.e2e_p99 = quantile(e2e, 0.99);
  r.e2e_max = e2e.empty() ? 0 : *std::max_element(e2e.begin(), e2e.end());
  r.listen = summary;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::string model;
  std::vector<double> rates = {120, 1000};
  double seconds = 5;
  int hands = 2;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--model") {
      model = v;
    } else if (a == "--seconds") {
      seconds = std::stod(v);
    } else if (a == "--hands") {
      hands = std::clamp(std::stoi(v), 1, 2);
    } else if (a == "--rates") {
      rates.clear();
      size_t at = 0;
      while (at < v.size()) {
        size_t comma = v.find(',', at);
        if (comma == std::string::npos) comma = v.size();
        rates.push_back(std::stod(v.substr(at, comma - at)));
        at = comma + 1;
      }
    }
  }
  if (model.empty()) {
    std::fprintf(stderr,
                 "usage: bench_stream --model M.pt [--rates 120,1000] [--seconds 5] [--hands 2]\n"
                 "  (a model: fingertrack export --from-reference DIR --out M.pt)\n");
    return 2;
  }
  core::set_log_level(core::LogLevel::kError);
  pieces(model);
  std::printf("%-8s %-6s %-9s %-9s %-22s %-22s %s\n", "rate/s", "hands", "frames", "results",
              "e2e p50 / p99 (us)", "listener p50 / p99", "dropped (late, dup, overflow)");
  for (double rate : rates) {
    const Result r = run(model, rate, seconds, hands);
    const stream::HandCounts t = r.listen.total();
    std::printf("%-8.0f %-6d %-9lld %-9lld %8.1f / %-11.1f %8.1f / %-11.1f %lld, %lld, %lld\n", r.rate, r.hands,
                static_cast<long long>(r.sent), static_cast<long long>(r.received), r.e2e_p50, r.e2e_p99,
                r.listen.latency_p50_us, r.listen.latency_p99_us, static_cast<long long>(t.late),
                static_cast<long long>(t.duplicate), static_cast<long long>(r.listen.overflow));
  }
  return 0;
}
