// End to end over loopback with real processes and another client library:
//   fingertrack stream SESSION.h5 -> fingertrack track --listen -> osc_receiver.py (pyliblo)
// The results must be those of `fingertrack track --h5` on the same session (1e-5), also
// with two hands at once, the binary packet form, a sender restart, and injected faults
// (then every counter is checked against what the sender did, and every tracked frame
// against the Tracker run in-process on exactly the frames the listener took).
#include <gmock/gmock.h>

#include <cmath>
#include <map>
#include <regex>

#include "fingertrack/core/rotation.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/marker_table.h"
#include "fingertrack/io/session.h"
#include "fingertrack/runtime/tracker.h"
#include "kinematic_session.h"
#include "stream_test_util.h"
#include "test_support.h"

namespace fingertrack {
namespace {

using testing::Child;
using testing::OscRow;
using testing::run_cli;

constexpr int kFrames = 150;
constexpr int kMarkers = 9;
constexpr int kJoints = 26;

// Received results of one hand, per seq, in arrival order.
struct HandResults {
  std::vector<uint32_t> seqs;                    // /frame messages in arrival order
  std::vector<int> status;
  std::vector<std::vector<float>> angles, wrist, markers;
};

struct LiveRun {
  std::string listener_log, stream_output;
  int listener_exit = -99;
  std::map<std::string, HandResults> hands;
  int64_t name_rows = 0;
};

// Numbers of the listener's summary line.
struct ListenCounts {
  int64_t in = -1, tracked = -1, held = -1, no_pose = -1, late = -1, duplicate = -1, overflow = -1,
          lost = -1, resets = -1;
};
ListenCounts parse_listen_line(const std::string& log) {
  const std::regex re(
      "listen: (\\d+) frames in, (\\d+) tracked \\((\\d+) held, (\\d+) no pose\\), dropped (\\d+) late, (\\d+) "
      "duplicate, (\\d+) overflow.* (\\d+) lost, (\\d+) resets");
  std::smatch m;
  ListenCounts c;
  if (!std::regex_search(log, m, re)) return c;
  c.in = std::stoll(m[1]);
  c.tracked = std::stoll(m[2]);
  c.held = std::stoll(m[3]);
  c.no_pose = std::stoll(m[4]);
  c.late = std::stoll(m[5]);
  c.duplicate = std::stoll(m[6]);
  c.overflow = std::stoll(m[7]);
  c.lost = std::stoll(m[8]);
  c.resets = std::stoll(m[9]);
  return c;
}

class Live : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir;
    auto r = run_cli("-q export --from-reference " + testing::shared_data("pavllo2018") + " --hand-model " +
                     testing::config_path("hand/pavllo2018.toml") + " --out " + model());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    // Two takes of 1.5 s at 100 Hz: a finger tip hidden for 0.3 s, a few frames with most
    // markers hidden (held), the second one a right hand moving otherwise.
    for (int k = 0; k < 2; ++k) {
      testing::KinematicSessionOptions o;
      o.frames = kFrames;
      o.fps = 100;
      o.name = k == 0 ? "S1_left" : "S1_right";
      io::Session s = testing::make_kinematic_session(
          testing::reference_hand(), o,
          [&](double t, double* q) {
            for (int j = 0; j < testing::reference_hand().num_dofs(); ++j)
              q[j] = 0.2 + 0.15 * std::sin((5.0 + k) * t + j + 1.3 * k);
          },
          [&](double t) {
            Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
            X.linear() = Eigen::AngleAxisd((1.0 - 2.0 * k) * t, Eigen::Vector3d::UnitY()).toRotationMatrix();
            X.translation() = Eigen::Vector3d(0.1 * t + 0.3 * k, 1.0, 0.2);
            return X;
          },
          [&](int64_t t, int m) {
            return (m == 5 + k && t >= 40 && t < 70) || (t >= 100 && t < 105 && m >= 2);
          });
      s.hand = k == 0 ? own() : other();
      io::write_session(session(k), s);
      r = run_cli("-q track --model " + model() + " --in " + session(k) + " --h5 " + pred_path(k));
      ASSERT_EQ(r.exit_code, 0) << r.output;
      sessions_[k] = io::read_session(session(k));
      preds_[k] = io::read_session(pred_path(k));
      ASSERT_EQ(preds_[k].pred_angles.size(), size_t(kFrames * kJoints));
    }
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string model() { return dir_->file("ref.pt"); }
  // The hand the model is of (its hand model's `hand`), and the other one: session 0 is the
  // model's own hand, so a listener with --model alone tracks it.
  static std::string own() { return testing::reference_hand().hand_side(); }
  static std::string other() { return own() == "left" ? "right" : "left"; }
  static std::string session(int k) { return dir_->file(k == 0 ? "left.h5" : "right.h5"); }
  static std::string pred_path(int k) { return dir_->file(k == 0 ? "pred_left.h5" : "pred_right.h5"); }

  // Receiver, listener, then each stream command; the listener stopped by `stop_signal` once
  // the receiver has `expect` results (0: when none came for 1.5 s; the deadlines bound both).
  LiveRun run(const std::vector<std::string>& stream_args, const std::vector<std::string>& listener_args,
              int expect, int stop_signal = SIGTERM) {
    LiveRun out;
    const std::string rx_csv = dir_->file("rx.csv");
    std::remove(rx_csv.c_str());
    Child rx({FT_PYTHON, testing::source_dir() + "/tests/stream/osc_receiver.py", "--out", rx_csv, "--idle",
              expect > 0 ? "30" : "1.5", "--expect", std::to_string(expect), "--timeout", "90"},
             dir_->file("rx.log"));
    EXPECT_TRUE(rx.started());
    const std::string rx_port = rx.wait_for("ready (\\d+)", 30);
    EXPECT_FALSE(rx_port.empty()) << rx.log();
    if (rx_port.empty()) return out;
    std::vector<std::string> argv = {FT_CLI_PATH, "track", "--listen", "osc.udp://127.0.0.1:0", "--send",
                                     "osc.udp://127.0.0.1:" + rx_port, "--model", model()};
    argv.insert(argv.end(), listener_args.begin(), listener_args.end());
    Child listener(argv, dir_->file("listen.log"));
    const std::string port = listener.wait_for("listening on osc\\.udp://127\\.0\\.0\\.1:(\\d+)", 60);
    EXPECT_FALSE(port.empty()) << listener.log();
    if (port.empty()) return out;
    for (const std::string& args : stream_args) {
      const auto r = run_cli("stream " + args + " --to osc.udp://127.0.0.1:" + port);
      EXPECT_EQ(r.exit_code, 0) << r.output;
      out.stream_output += r.output;
    }
    EXPECT_EQ(rx.wait(60), 0) << rx.log();
    listener.signal(stop_signal);
    out.listener_exit = listener.wait(30);
    out.listener_log = listener.log();
    for (const OscRow& row : testing::read_osc_rows(rx_csv)) {
      const size_t a = row.path.find('/', 4);
      if (row.path.rfind("/ft/", 0) != 0 || a == std::string::npos) continue;
      const std::string hand = row.path.substr(4, a - 4), what = row.path.substr(a + 1);
      HandResults& h = out.hands[hand];
      if (what.find("_names") != std::string::npos) {
        ++out.name_rows;
        continue;
      }
      std::vector<float> v;
      for (size_t k = 1; k < row.args.size(); ++k) v.push_back(float(row.num(k)));
      if (what == "frame") {
        h.seqs.push_back(uint32_t(std::stoll(row.args[0])));
        h.status.push_back(int(row.num(2)));
      } else if (what == "angles") {
        h.angles.push_back(v);
      } else if (what == "wrist") {
        h.wrist.push_back(v);
      } else if (what == "markers") {
        h.markers.push_back(v);
      }
    }
    return out;
  }

  // Received results [from, from + n) of a hand equal `track --h5` of session k, frame by seq.
  static void expect_matches_replay(const HandResults& h, int k, size_t from, size_t n) {
    const io::Session& p = preds_[k];
    ASSERT_GE(h.seqs.size(), from + n);
    ASSERT_EQ(h.angles.size(), h.seqs.size());
    ASSERT_EQ(h.wrist.size(), h.seqs.size());
    ASSERT_EQ(h.markers.size(), h.seqs.size());
    double worst = 0;
    for (size_t i = from; i < from + n; ++i) {
      const size_t t = h.seqs[i];
      ASSERT_LT(t, size_t(kFrames));
      ASSERT_EQ(h.angles[i].size(), size_t(kJoints));
      for (int j = 0; j < kJoints; ++j)
        worst = std::max(worst, double(std::abs(h.angles[i][size_t(j)] - p.pred_angles[t * kJoints + size_t(j)])));
      const float* X = &p.pred_X_WH[t * 7];
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(h.wrist[i][size_t(c)], X[c], 1e-5) << t;
      // The same rotation (a quaternion and its negative are one).
      double dot = 0;
      for (int c = 0; c < 4; ++c) dot += double(h.wrist[i][size_t(3 + c)]) * X[3 + c];
      EXPECT_NEAR(std::abs(dot), 1.0, 1e-5) << t;
      for (int m = 0; m < kMarkers; ++m) {
        for (int c = 0; c < 3; ++c)
          EXPECT_NEAR(h.markers[i][size_t(4 * m + c)], p.markers_p_W[(t * kMarkers + size_t(m)) * 3 + size_t(c)], 1e-5)
              << t << " " << m;
        EXPECT_EQ(h.markers[i][size_t(4 * m + 3)], float(p.pred_filled[t * kMarkers + size_t(m)])) << t << " " << m;
      }
    }
    EXPECT_LE(worst, 1e-5) << "largest angle difference to track --h5 (rad)";
  }

  static testing::TempDir* dir_;
  static io::Session sessions_[2], preds_[2];
};
testing::TempDir* Live::dir_ = nullptr;
io::Session Live::sessions_[2], Live::preds_[2];

TEST_F(Live, TwoHandsMatchTheReplay) {
  const LiveRun r = run({session(0) + " " + session(1) + " --speed 2"}, {"--model-right", model()}, 2 * kFrames);
  EXPECT_EQ(r.listener_exit, 0) << r.listener_log;
  const ListenCounts c = parse_listen_line(r.listener_log);
  EXPECT_EQ(c.in, 2 * kFrames) << r.listener_log;
  EXPECT_EQ(c.tracked, 2 * kFrames);
  EXPECT_EQ(c.held, 2 * 5);
  EXPECT_EQ(c.late + c.duplicate + c.overflow + c.lost + c.resets, 0);
  EXPECT_THAT(r.listener_log, ::testing::HasSubstr("0 bad packets, 0 bad markers"));
  EXPECT_THAT(r.listener_log, ::testing::HasSubstr("latency p50"));
  ASSERT_EQ(r.hands.count(own()), 1u);
  ASSERT_EQ(r.hands.count(other()), 1u);
  EXPECT_EQ(r.hands.at(own()).seqs.size(), size_t(kFrames));
  EXPECT_EQ(r.hands.at(other()).seqs.size(), size_t(kFrames));
  expect_matches_replay(r.hands.at(own()), 0, 0, kFrames);
  expect_matches_replay(r.hands.at(other()), 1, 0, kFrames);
  EXPECT_GT(r.name_rows, 0) << "joint, bone and marker names are sent";
  EXPECT_THAT(r.listener_log, ::testing::HasSubstr("0 resets; 0 visible markers rejected as outliers"));
}

// The same take sent twice (the second time in the binary form), stopped with Ctrl-C: the
// listener resets at the restart and the second pass gives the replay's results again.
TEST_F(Live, SenderRestartResetsTheTracker) {
  const LiveRun r = run({session(0) + " --speed 4", session(0) + " --speed 4 --binary"}, {}, 2 * kFrames, SIGINT);
  EXPECT_EQ(r.listener_exit, 0) << r.listener_log;
  const ListenCounts c = parse_listen_line(r.listener_log);
  EXPECT_EQ(c.in, 2 * kFrames) << r.listener_log;
  EXPECT_EQ(c.tracked, 2 * kFrames);
  EXPECT_EQ(c.resets, 1);
  EXPECT_EQ(c.late + c.duplicate + c.overflow + c.lost, 0);
  ASSERT_EQ(r.hands.count(own()), 1u);
  const HandResults& h = r.hands.at(own());
  ASSERT_EQ(h.seqs.size(), size_t(2 * kFrames));
  expect_matches_replay(h, 0, 0, kFrames);
  expect_matches_replay(h, 0, kFrames, kFrames);
}

// 5 % dropped, 5 % reordered, 3 % duplicated (seeded): the listener's counters say what the
// sender did, and every frame it tracked is what the Tracker gives on exactly that sequence.
TEST_F(Live, FaultsAreCountedAndTrackedFramesValid) {
  const LiveRun r = run({session(0) + " --speed 2 --drop 0.05 --reorder 0.05 --duplicate 0.03 --seed 3"}, {}, 0);
  EXPECT_EQ(r.listener_exit, 0) << r.listener_log;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.stream_output, m,
                                std::regex("(\\d+) sent, (\\d+) dropped, (\\d+) reordered, (\\d+) duplicated")))
      << r.stream_output;
  const int64_t sent = std::stoll(m[1]), dropped = std::stoll(m[2]), reordered = std::stoll(m[3]),
                duplicated = std::stoll(m[4]);
  EXPECT_GT(dropped, 0);
  EXPECT_GT(reordered, 0);
  EXPECT_GT(duplicated, 0);
  EXPECT_EQ(sent, kFrames - dropped + duplicated);
  const ListenCounts c = parse_listen_line(r.listener_log);
  EXPECT_EQ(c.in, sent) << r.listener_log;
  EXPECT_EQ(c.late, reordered);
  EXPECT_EQ(c.duplicate, duplicated);
  EXPECT_EQ(c.overflow, 0);
  EXPECT_EQ(c.resets, 0);
  EXPECT_EQ(c.tracked, sent - reordered - duplicated);
  // Gaps between tracked frames; a frame dropped at the very end leaves no gap.
  EXPECT_LE(c.lost, dropped);
  EXPECT_GE(c.lost, dropped - 2);

  ASSERT_EQ(r.hands.count(own()), 1u);
  const HandResults& h = r.hands.at(own());
  ASSERT_EQ(int64_t(h.seqs.size()), c.tracked);
  ASSERT_EQ(h.angles.size(), h.seqs.size());
  // The Tracker in-process on the frames the listener tracked, in its order.
  runtime::Tracker tr(model());
  const io::Session& s = sessions_[0];
  double worst = 0;
  for (size_t i = 0; i < h.seqs.size(); ++i) {
    const size_t t = h.seqs[i];
    ASSERT_LT(t, size_t(kFrames));
    if (i > 0) {
      ASSERT_GT(t, h.seqs[i - 1]) << "tracked frames go forward";
    }
    const runtime::TrackerFrame& f = tr.update(s.time[t], &s.markers_p_W[t * kMarkers * 3], &s.markers_visible[t * kMarkers],
                                      kMarkers);
    EXPECT_EQ(h.status[i], f.status == runtime::TrackStatus::kTracked ? 0 : f.status == runtime::TrackStatus::kHeld ? 1 : 2);
    for (int j = 0; j < kJoints; ++j) {
      const float a = h.angles[i][size_t(j)];
      ASSERT_TRUE(std::isfinite(a));
      EXPECT_GE(a, tr.joint_lower()[size_t(j)] - 1e-6f);
      EXPECT_LE(a, tr.joint_upper()[size_t(j)] + 1e-6f);
      worst = std::max(worst, double(std::abs(a - f.angles[size_t(j)])));
    }
  }
  EXPECT_LE(worst, 1e-5);
}

// A marker recording (here the left take as a CSV whose markers have other names, renamed
// back by a mapping config) streams like its session: the same results as the replay.
TEST_F(Live, AMarkerRecordingStreamsLikeItsSession) {
  io::MarkerRecording rec = testing::marker_recording_of(sessions_[0]);
  std::string map = "[markers]\n";
  for (std::string& n : rec.names) {
    map += "rec_" + n + " = \"" + n + "\"\n";
    n = "rec_" + n;
  }
  const std::string csv = dir_->file("left_rec.csv"), map_path = dir_->file("left_rec_map.toml");
  io::write_marker_csv(csv, rec);
  core::write_text_file_atomic(map_path, map);
  const LiveRun r = run({csv + " --hand " + own() + " --map " + map_path + " --speed 4"}, {}, kFrames);
  EXPECT_EQ(r.listener_exit, 0) << r.listener_log;
  const ListenCounts c = parse_listen_line(r.listener_log);
  EXPECT_EQ(c.in, kFrames) << r.listener_log;
  EXPECT_EQ(c.tracked, kFrames);
  ASSERT_EQ(r.hands.count(own()), 1u);
  expect_matches_replay(r.hands.at(own()), 0, 0, kFrames);
  // A fingertip (LMIF) 0.3 m off whenever it is seen: rejected in each of those frames (115:
  // hidden in frames 40-69 and 100-104), and the listener says so.
  io::MarkerRecording far = rec;
  for (int64_t t = 0; t < far.num_frames(); ++t) far.p[size_t(t) * size_t(kMarkers) * 3 + 5 * 3 + 1] += 0.3f;
  const std::string far_csv = dir_->file("left_far.csv");
  io::write_marker_csv(far_csv, far);
  const LiveRun f = run({far_csv + " --hand " + own() + " --map " + map_path + " --speed 4"}, {}, kFrames);
  EXPECT_THAT(f.listener_log, ::testing::HasSubstr("0 resets; 115 visible markers rejected as outliers"))
      << f.listener_log;
  // It names no hand, and the binary form's ids would be in the file's order: both refused.
  auto e = run_cli("stream " + csv + " --to osc.udp://127.0.0.1:9");
  EXPECT_EQ(e.exit_code, 1);
  EXPECT_THAT(e.output, ::testing::HasSubstr(csv + ": is a marker recording, which names no hand: give --hand"));
  e = run_cli("stream " + csv + " --hand " + own() + " --binary --to osc.udp://127.0.0.1:9");
  EXPECT_EQ(e.exit_code, 1);
  EXPECT_THAT(e.output, ::testing::HasSubstr("stream it as OSC"));
}

TEST_F(Live, BadCommandLinesAreOneLineErrors) {
  auto r = run_cli("track --listen osc.udp://127.0.0.1:0 --model " + model());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, ::testing::HasSubstr("--listen needs --send"));
  r = run_cli("track --listen osc.udp://127.0.0.1:0 --send osc.udp://127.0.0.1:9 --model " + model() + " --in " +
              session(0));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, ::testing::HasSubstr("--in, --out, --h5"));
  r = run_cli("track --listen 127.0.0.1:9000 --send osc.udp://127.0.0.1:9 --model " + model());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, ::testing::HasSubstr("--listen: '127.0.0.1:9000' is not an OSC UDP URL"));
  // --units (the replays' spelling) is --unit when live, never silently ignored.
  r = run_cli("track --listen osc.udp://127.0.0.1:0 --send osc.udp://127.0.0.1:9 --model " + model() +
              " --units mm --unit cm");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, ::testing::HasSubstr("--units: 'mm' and --unit 'cm' disagree"));
  r = run_cli("track --listen osc.udp://127.0.0.1:0 --send osc.udp://127.0.0.1:9 --model " + model() + " --units km");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, ::testing::HasSubstr("--unit: 'km' is not m, cm or mm"));
  r = run_cli("stream " + session(0) + " --to osc.udp://127.0.0.1:9 --drop 2");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, ::testing::HasSubstr("drop_p 2 must be a probability"));
  r = run_cli("stream " + session(0) + " " + session(0) + " --to osc.udp://127.0.0.1:9");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, ::testing::HasSubstr(own() + " hand like the first session"));
}

}  // namespace
}  // namespace fingertrack
