// The listener in-process, fed by a test socket: bad input of every kind is counted and
// tracking goes on; a flood leaves memory bounded; a slow tracker drops the oldest frames.
#include <gmock/gmock.h>
#include <lo/lo.h>

#include <cmath>
#include <fstream>
#include <random>
#include <thread>

#include "fingertrack/stream/listener.h"
#include "fingertrack/stream/protocol.h"
#include "kinematic_session.h"
#include "stream_test_util.h"
#include "test_support.h"

namespace fingertrack::stream {
namespace {

using fingertrack::testing::LoopbackSocket;

struct OscMessage {
  std::string path;
  std::string types;
  std::vector<double> nums;  // numeric arguments
};

// The messages of a result datagram (a bundle, or a message).
std::vector<OscMessage> parse_datagram(std::vector<uint8_t> d) {
  std::vector<OscMessage> out;
  auto one = [&](uint8_t* p, size_t n) {
    lo_message m = lo_message_deserialise(p, n, nullptr);
    if (!m) return;
    OscMessage r;
    r.path = reinterpret_cast<const char*>(p);
    r.types = lo_message_get_types(m);
    lo_arg** argv = lo_message_get_argv(m);
    for (size_t k = 0; k < r.types.size(); ++k) {
      const char t = r.types[k];
      r.nums.push_back(t == 'i' ? argv[k]->i : t == 'f' ? argv[k]->f : t == 'd' ? argv[k]->d : NAN);
    }
    lo_message_free(m);
    out.push_back(std::move(r));
  };
  if (d.size() >= 16 && std::memcmp(d.data(), "#bundle", 8) == 0) {
    size_t at = 16;
    while (at + 4 <= d.size()) {
      const uint32_t n = (uint32_t(d[at]) << 24) | (uint32_t(d[at + 1]) << 16) | (uint32_t(d[at + 2]) << 8) | d[at + 3];
      at += 4;
      if (n > d.size() - at) break;
      one(d.data() + at, n);
      at += n;
    }
  } else if (!d.empty()) {
    one(d.data(), d.size());
  }
  return out;
}

int64_t rss_kb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stoll(line.substr(6));
  return -1;
}

class ListenerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fingertrack::testing::TempDir;
    const auto r = fingertrack::testing::run_cli(
        "-q export --from-reference " + fingertrack::testing::shared_data("pavllo2018") + " --hand-model " +
        fingertrack::testing::config_path("hand/pavllo2018.toml") + " --out " + model());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string model() { return dir_->file("ref.pt"); }
  // The hand the model is of (its hand model's `hand`): the frames are sent as that hand.
  static int side() { return parse_hand(fingertrack::testing::reference_hand().hand_side()); }
  static std::string path(const std::string& what) { return std::string("/ft/") + hand_name(side()) + "/" + what; }

  void start(int queue_frames = 16) {
    ListenOptions o;
    o.listen_url = "osc.udp://127.0.0.1:0";
    o.send_url = "osc.udp://127.0.0.1:" + std::to_string(out_.port());
    o.model = model();
    o.queue_frames = queue_frames;
    listener_ = std::make_unique<Listener>(o);
    const std::string url = listener_->listen_url();
    port_ = std::stoi(url.substr(url.rfind(':') + 1));
    thread_ = std::thread([this] { summary_ = listener_->run(stop_); });
  }
  ListenSummary finish() {
    stop_ = true;
    thread_.join();
    return summary_;
  }
  void TearDown() override {
    if (thread_.joinable()) finish();
  }

  // A moving hand's frame t of the reference glove (9 markers, model order), all visible.
  MarkerFrame frame(uint32_t seq) const {
    const hand::HandModel& hand = fingertrack::testing::reference_hand();
    hand::HandData d = hand.make_data();
    std::vector<double> q(size_t(hand.num_dofs()));
    for (int k = 0; k < hand.num_dofs(); ++k) q[size_t(k)] = 0.2 + 0.15 * std::sin(0.05 * seq + k);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Vector3d(0.001 * seq, 1.0, 0.2);
    hand.forward_kinematics(X, q.data(), &d);
    MarkerFrame f;
    f.hand = side();
    f.seq = seq;
    f.time_s = 0.01 * seq;
    for (int m = 0; m < hand.num_markers(); ++m) {
      for (int k = 0; k < 3; ++k) f.p_W.push_back(float(d.p_WM(k, m)));
      f.visible.push_back(1);
    }
    return f;
  }
  void send(const MarkerFrame& f, bool binary = false) {
    std::vector<uint8_t> b;
    if (binary)
      encode_frame_binary(f, &b);
    else
      encode_frame_osc(f, &b);
    ASSERT_TRUE(in_.send_to(port_, b));
  }
  // Reads the results waiting (the socket buffer fills up while a test sends a burst).
  void drain() {
    while (!out_.receive(100).empty()) {
    }
  }
  // Waits for the result of frame `seq` (skipping others and the name lists); its /frame message.
  OscMessage await_result(uint32_t seq) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < deadline) {
      const std::vector<uint8_t> d = out_.receive(2000);
      if (d.empty()) break;
      for (const OscMessage& m : parse_datagram(d))
        if (m.path == path("frame") && uint32_t(int32_t(m.nums[0])) == seq) return m;
    }
    ADD_FAILURE() << "no result for frame " << seq;
    return {};
  }

  static fingertrack::testing::TempDir* dir_;
  LoopbackSocket in_, out_;
  int port_ = 0;
  std::unique_ptr<Listener> listener_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  ListenSummary summary_;
};
fingertrack::testing::TempDir* ListenerTest::dir_ = nullptr;

TEST_F(ListenerTest, ResultsCarryTheTrackerOutput) {
  start();
  send(frame(0));
  send(frame(1), /*binary=*/true);
  // The result bundle of frame 1, all five messages.
  std::vector<OscMessage> msgs;
  for (int i = 0; i < 100 && msgs.empty(); ++i) {
    const auto d = out_.receive(3000);
    ASSERT_FALSE(d.empty()) << "no result";
    auto m = parse_datagram(d);
    if (!m.empty() && m[0].path == path("frame") && m[0].nums[0] == 1) msgs = m;
  }
  ASSERT_EQ(msgs.size(), 5u);
  EXPECT_EQ(msgs[0].types, "idiiif");
  EXPECT_EQ(msgs[0].nums[1], 0.01);  // time
  EXPECT_EQ(msgs[0].nums[2], 0);     // tracked
  EXPECT_EQ(msgs[0].nums[3], 9);     // visible
  EXPECT_EQ(msgs[1].path, path("wrist"));
  EXPECT_EQ(msgs[1].types, "iffffff" "f");
  EXPECT_NEAR(msgs[1].nums[1], 0.001, 0.003);  // the wrist is where the frame put it
  EXPECT_NEAR(msgs[1].nums[2], 1.0, 0.003);
  EXPECT_EQ(msgs[2].path, path("angles"));
  EXPECT_EQ(msgs[2].types.size(), 1u + 26u);
  EXPECT_EQ(msgs[3].path, path("bones"));
  EXPECT_EQ((msgs[3].types.size() - 1) % 4, 0u);
  EXPECT_EQ(msgs[4].path, path("markers"));
  EXPECT_EQ(msgs[4].types.size(), 1u + 9u * 4u);
  const ListenSummary s = finish();
  EXPECT_EQ(s.hands[size_t(side())].tracked, 2);
  EXPECT_EQ(s.decode.total_issues(), 0);
  EXPECT_EQ(s.latency_count, 2);
  EXPECT_GT(s.latency_p50_us, 0);
}

// One of each bad input, paced so that the kernel drops none: each counted as its kind,
// the frames around them tracked.
TEST_F(ListenerTest, BadInputIsCountedPerKindAndTrackingGoesOn) {
  start();
  send(frame(0));
  await_result(0);
  std::mt19937_64 rng(5);
  std::vector<uint8_t> junk;
  const int n_random = 500;
  int not_osc = 0;
  for (int i = 0; i < n_random; ++i) {
    junk.resize(1 + rng() % 1400);
    for (uint8_t& b : junk) b = uint8_t(rng());
    if (junk[0] == '/' || junk[0] == '#' || (junk.size() >= 4 && std::memcmp(junk.data(), "FTM1", 4) == 0))
      junk[0] = 'x';
    ++not_osc;
    ASSERT_TRUE(in_.send_to(port_, junk));
    if (i % 50 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  MarkerFrame f = frame(1);
  f.p_W[0] = NAN;  // marker 0: not seen, frame tracked
  send(f);
  f = frame(2);
  f.p_W[4] = 1e30f;  // marker 1: beyond 10 km
  send(f);
  f = frame(3);
  for (int k = 0; k < 3; ++k) {  // 12 markers for a 9-marker model
    f.p_W.insert(f.p_W.end(), {0.f, 0.f, 0.f});
    f.visible.push_back(1);
  }
  send(f);        // OSC: ids 9..11 out of range
  send(f, true);  // binary: the same
  std::vector<uint8_t> b;
  encode_frame_binary(frame(3), &b);
  b.pop_back();
  ASSERT_TRUE(in_.send_to(port_, b));  // binary cut short
  send(frame(4));
  await_result(4);
  const ListenSummary s = finish();
  const auto& is = s.decode.issues;
  EXPECT_EQ(is[size_t(PacketIssue::kNotOsc)], not_osc);
  EXPECT_EQ(is[size_t(PacketIssue::kNonFinite)], 1);
  EXPECT_EQ(is[size_t(PacketIssue::kOutOfRange)], 1);
  EXPECT_EQ(is[size_t(PacketIssue::kBadMarkerId)], 2);
  EXPECT_EQ(is[size_t(PacketIssue::kBinarySize)], 1);
  EXPECT_EQ(s.decode.total_issues(), not_osc + 5);
  EXPECT_EQ(s.hands[size_t(side())].tracked, 4);  // frames 0, 1, 2, 4
  EXPECT_THAT(s.line(), ::testing::HasSubstr("4 frames in, 4 tracked"));
  EXPECT_THAT(s.line(), ::testing::HasSubstr(std::to_string(not_osc + 3) + " bad packets, 2 bad markers"));
}

// 200k datagrams as fast as one thread sends them: the kernel and the listener drop what they
// must, memory stays put, and frames after the flood are tracked.
TEST_F(ListenerTest, FloodLeavesMemoryBoundedAndTrackingAlive) {
  start();
  send(frame(0));
  await_result(0);
  const int64_t rss_before = rss_kb();
  std::mt19937_64 rng(9);
  std::vector<uint8_t> junk;
  std::vector<uint8_t> valid;
  const int n = 200000;
  int64_t sent_frames = 0;
  for (int i = 0; i < n; ++i) {
    if (i % 4 == 0) {  // a quarter valid frames, far in the future of the stream (tracked)
      encode_frame_osc(frame(uint32_t(1 + i)), &valid);
      sent_frames += in_.send_to(port_, valid) ? 1 : 0;
      continue;
    }
    junk.resize(1 + rng() % 1000);
    for (uint8_t& b : junk) b = uint8_t(rng());
    in_.send_to(port_, junk);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  drain();
  send(frame(uint32_t(n + 10)));
  await_result(uint32_t(n + 10));
  const int64_t rss_after = rss_kb();
  const ListenSummary s = finish();
  EXPECT_LT(rss_after - rss_before, 16 * 1024) << "kB grown during the flood";
  EXPECT_LE(s.decode.packets, n + 2);
  EXPECT_GT(s.decode.total_issues(), 0);
  // Every frame that came in was tracked or dropped for a counted reason.
  const HandCounts& h = s.hands[size_t(side())];
  EXPECT_EQ(s.decode.frames, h.frames_in + s.overflow);
  EXPECT_EQ(h.frames_in, h.tracked + h.held + h.no_pose + h.late + h.duplicate + h.tracker_errors);
  EXPECT_LE(s.decode.frames, sent_frames + 2);
  EXPECT_GE(h.tracked, 2);
  std::printf("flood: %s\n%s", s.line().c_str(), s.details().c_str());
}

// A tracker slower than the frames (a 4-frame queue, frames sent at once): the oldest
// waiting frames give way, the newest is tracked.
TEST_F(ListenerTest, FullQueueDropsTheOldestFrames) {
  start(/*queue_frames=*/4);
  const int n = 3000;
  std::vector<std::vector<uint8_t>> packets(n);
  for (int i = 0; i < n; ++i) encode_frame_osc(frame(uint32_t(i)), &packets[size_t(i)]);
  for (const auto& p : packets) in_.send_to(port_, p);
  // The kernel may drop some of the burst too; a frame after it is tracked.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  drain();
  send(frame(uint32_t(n)));
  await_result(uint32_t(n));
  const ListenSummary s = finish();
  EXPECT_GT(s.overflow, 0) << s.line();
  const HandCounts& h = s.hands[size_t(side())];
  EXPECT_EQ(s.decode.frames, h.frames_in + s.overflow);
  EXPECT_EQ(h.tracked + h.held + h.no_pose, h.frames_in);
  std::printf("queue: %s\n", s.line().c_str());
}

TEST(ListenOptions, ValidateNamesTheField) {
  ListenOptions o;
  o.listen_url = "osc.udp://127.0.0.1:0";
  o.send_url = "osc.udp://127.0.0.1:9";
  o.model = "m.pt";
  o.queue_frames = 0;
  EXPECT_THAT(fingertrack::testing::error_of([&] { o.validate(); }), ::testing::HasSubstr("queue_frames 0"));
  o.queue_frames = 16;
  o.position_scale = -1;
  EXPECT_THAT(fingertrack::testing::error_of([&] { o.validate(); }), ::testing::HasSubstr("position_scale -1"));
  o.position_scale = 1;
  o.model.clear();
  EXPECT_THAT(fingertrack::testing::error_of([&] { o.validate(); }), ::testing::HasSubstr("no model"));
}

TEST_F(ListenerTest, BadUrlsAreNamed) {
  ListenOptions o;
  o.send_url = "osc.udp://127.0.0.1:9";
  o.model = model();
  const std::pair<const char*, const char*> cases[] = {
      {"udp://127.0.0.1:9000", "is not an OSC UDP URL"},
      {"osc.udp://127.0.0.1", "has no port"},
      {"osc.udp://127.0.0.1:99999", "port '99999' is not a number in 0..65535"},
      {"osc.udp://no.such.host.invalid:9000", "cannot resolve host 'no.such.host.invalid'"},
      {"osc.udp://8.8.8.8:9000", "cannot listen on osc.udp://8.8.8.8:9000"}};
  for (const auto& [url, message] : cases) {
    o.listen_url = url;
    const std::string e = fingertrack::testing::error_of([&] { Listener l(o); });
    EXPECT_THAT(e, ::testing::HasSubstr("--listen")) << url;
    EXPECT_THAT(e, ::testing::HasSubstr(message)) << url;
  }
}

}  // namespace
}  // namespace fingertrack::stream
