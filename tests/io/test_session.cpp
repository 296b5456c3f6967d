// Session files: round trip, every kind of bad input, atomic writes, h5py interop.
#include <gmock/gmock.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/describe.h"
#include "fingertrack/io/session.h"
#include "session_fixture.h"
#include "test_support.h"

namespace fingertrack::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::TempDir;

template <typename V>
bool bit_equal(const V& a, const V& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0);
}

void expect_same(const Session& a, const Session& b) {
  EXPECT_EQ(a.format_version, b.format_version);
  EXPECT_EQ(a.subject, b.subject);
  EXPECT_EQ(a.session, b.session);
  EXPECT_EQ(a.hand, b.hand);
  EXPECT_EQ(a.fps, b.fps);
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.marker_names, b.marker_names);
  EXPECT_EQ(a.sensor_names, b.sensor_names);
  EXPECT_EQ(a.joint_names, b.joint_names);
  EXPECT_EQ(a.hand_model, b.hand_model);
  EXPECT_EQ(a.created_by, b.created_by);
  EXPECT_EQ(a.has_calibration_pose(), b.has_calibration_pose());
  if (a.has_calibration_pose()) {
    EXPECT_EQ(a.calibration_pose_begin_s, b.calibration_pose_begin_s);
    EXPECT_EQ(a.calibration_pose_end_s, b.calibration_pose_end_s);
  }
  EXPECT_EQ(a.num_frames, b.num_frames);
  EXPECT_TRUE(bit_equal(a.time, b.time));
  EXPECT_TRUE(bit_equal(a.markers_p_W, b.markers_p_W));
  EXPECT_TRUE(bit_equal(a.markers_visible, b.markers_visible));
  EXPECT_TRUE(bit_equal(a.imu_q_WS, b.imu_q_WS));
  EXPECT_TRUE(bit_equal(a.truth_angles, b.truth_angles));
  EXPECT_TRUE(bit_equal(a.truth_X_WH, b.truth_X_WH));
  EXPECT_TRUE(bit_equal(a.fused_angles, b.fused_angles));
  EXPECT_TRUE(bit_equal(a.fused_X_WH, b.fused_X_WH));
  EXPECT_TRUE(bit_equal(a.fused_valid, b.fused_valid));
  EXPECT_TRUE(bit_equal(a.fused_residual, b.fused_residual));
  EXPECT_TRUE(bit_equal(a.pred_angles, b.pred_angles));
  EXPECT_TRUE(bit_equal(a.pred_X_WH, b.pred_X_WH));
  EXPECT_TRUE(bit_equal(a.pred_filled, b.pred_filled));
}

std::string read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}
void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f << bytes;
}

testing::CommandResult run_python(const std::string& script, const std::string& args) {
  testing::CommandResult r;
  const std::string cmd = std::string(FT_PYTHON) + " " + script + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) r.output.append(buf, n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// Expects read_session(path) to throw an InputError whose message names the file and
// contains every one of `parts`.
void expect_read_error(const std::string& path, const std::vector<std::string>& parts) {
  try {
    read_session(path);
    ADD_FAILURE() << "no error reading " << path;
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    for (const auto& p : parts) EXPECT_THAT(e.what(), HasSubstr(p)) << "reading " << path;
  }
}

TEST(SessionFile, RoundTripAllGroupsIsBitExact) {
  TempDir dir;
  const Session s = testing::make_fixture_session();
  ASSERT_TRUE(s.has_truth() && s.has_fused() && s.has_pred());
  write_session(dir.file("s.h5"), s);
  const Session r = read_session(dir.file("s.h5"));
  expect_same(s, r);
  // NaN survives where the schema puts it.
  EXPECT_TRUE(std::isnan(r.markers_p_W[0]));
  EXPECT_TRUE(std::isnan(r.fused_angles[100 * 4]));
  EXPECT_TRUE(std::isnan(r.pred_angles[5 * 4 + 1]));
}

TEST(SessionFile, CalibrationPoseAttributesRoundTripAndStayOptional) {
  TempDir dir;
  Session s = testing::make_fixture_session();
  write_session(dir.file("none.h5"), s);
  EXPECT_FALSE(read_session(dir.file("none.h5")).has_calibration_pose());
  s.calibration_pose_begin_s = 0.25;
  s.calibration_pose_end_s = 2.5;
  write_session(dir.file("pose.h5"), s);
  const Session r = read_session(dir.file("pose.h5"));
  ASSERT_TRUE(r.has_calibration_pose());
  EXPECT_EQ(r.calibration_pose_begin_s, 0.25);
  EXPECT_EQ(r.calibration_pose_end_s, 2.5);
  EXPECT_EQ(read_session_info(dir.file("pose.h5")).calibration_pose_end_s, 2.5);
}

TEST(SessionFile, RoundTripWithoutSensorsOrOptionalGroups) {
  TempDir dir;
  testing::FixtureOptions o;
  o.sensors = o.truth = o.fused = o.pred = false;
  o.frames = 10;
  const Session s = testing::make_fixture_session(o);
  write_session(dir.file("s.h5"), s);
  const Session r = read_session(dir.file("s.h5"));
  expect_same(s, r);
  EXPECT_FALSE(r.has_truth() || r.has_fused() || r.has_pred());
  EXPECT_EQ(r.num_sensors(), 0);
}

// track --h5 with a marker-only model: /pred holds the filled markers and the pose but no
// angles (J = 0); the filled hidden markers are finite, which only /pred/filled allows.
TEST(SessionFile, RoundTripOfPredWithoutAngles) {
  TempDir dir;
  testing::FixtureOptions o;
  o.truth = o.fused = false;
  o.frames = 50;
  Session s = testing::make_fixture_session(o);
  s.joint_names.clear();
  s.pred_angles.clear();
  int64_t filled = 0;
  for (size_t i = 0; i < s.pred_filled.size(); ++i) {
    if (!s.pred_filled[i] || i % 2) continue;  // half filled with a position, half NaN
    for (int k = 0; k < 3; ++k) s.markers_p_W[i * 3 + k] = 0.1f * float(k + 1);
    ++filled;
  }
  ASSERT_GT(filled, 0);
  ASSERT_TRUE(s.has_pred());
  write_session(dir.file("pred.h5"), s);
  const Session r = read_session(dir.file("pred.h5"));
  expect_same(s, r);
  EXPECT_TRUE(r.has_pred());
  EXPECT_EQ(r.num_joints(), 0);
  EXPECT_TRUE(r.pred_angles.empty());
  std::ostringstream text;
  DescribeOptions d;
  d.path = dir.file("pred.h5");
  describe_path(d, text);
  EXPECT_THAT(text.str(), HasSubstr("groups           markers imu pred"));
  EXPECT_THAT(text.str(), HasSubstr("no angles (a marker-only model)"));
  // Read without /pred (as train, evaluate and track --in do), the file is still valid.
  SessionReadOptions no_pred;
  no_pred.pred = false;
  const Session m = read_session(dir.file("pred.h5"), no_pred);
  EXPECT_FALSE(m.has_pred());
  EXPECT_TRUE(bit_equal(m.markers_p_W, s.markers_p_W));
  // Without /pred the same finite hidden markers are refused: the group is what allows them.
  s.pred_filled.clear();
  s.pred_X_WH.clear();
  EXPECT_THAT(testing::error_of([&] { write_session(dir.file("nopred.h5"), s); }),
              HasSubstr("is not visible but its position is not NaN"));
}

TEST(SessionFile, RoundTripOfAnEmptySession) {
  TempDir dir;
  testing::FixtureOptions o;
  o.frames = 0;
  const Session s = testing::make_fixture_session(o);
  write_session(dir.file("s.h5"), s);
  const Session r = read_session(dir.file("s.h5"));
  EXPECT_EQ(r.num_frames, 0);
  EXPECT_EQ(r.marker_names, s.marker_names);
}

TEST(SessionFile, ReadOptionsAndInfoSkipArrays) {
  TempDir dir;
  const Session s = testing::make_fixture_session();
  write_session(dir.file("s.h5"), s);
  SessionReadOptions opt;
  opt.imu = opt.truth = opt.pred = false;
  const Session r = read_session(dir.file("s.h5"), opt);
  EXPECT_EQ(r.num_frames, s.num_frames);
  EXPECT_TRUE(bit_equal(r.markers_p_W, s.markers_p_W));
  EXPECT_TRUE(r.imu_q_WS.empty());
  EXPECT_FALSE(r.has_truth());
  EXPECT_TRUE(r.has_fused());
  EXPECT_FALSE(r.has_pred());

  const Session info = read_session_info(dir.file("s.h5"));
  EXPECT_EQ(info.num_frames, s.num_frames);
  EXPECT_EQ(info.subject, "S1");
  EXPECT_EQ(info.joint_names, s.joint_names);
  EXPECT_EQ(info.hand_model, s.hand_model);
  EXPECT_TRUE(info.time.empty() && info.markers_p_W.empty() && info.fused_angles.empty());
}

TEST(SessionFile, MissingGarbageEmptyAndTruncatedFilesAreInputErrors) {
  TempDir dir;
  expect_read_error(dir.file("nope.h5"), {"file not found"});
  expect_read_error(dir.path(), {"is a directory"});
  write_bytes(dir.file("garbage.h5"), "this is not an HDF5 file\n");
  expect_read_error(dir.file("garbage.h5"), {"not an HDF5 file"});
  write_bytes(dir.file("empty.h5"), "");
  expect_read_error(dir.file("empty.h5"), {"not an HDF5 file"});

  write_session(dir.file("good.h5"), testing::make_fixture_session());
  const std::string bytes = read_bytes(dir.file("good.h5"));
  for (double frac : {0.5, 0.9}) {
    const std::string p = dir.file("truncated" + std::to_string(int(frac * 100)) + ".h5");
    write_bytes(p, bytes.substr(0, size_t(double(bytes.size()) * frac)));
    expect_read_error(p, {"truncated or corrupt"});
  }
  // Garbage after an intact header: the superblock claims more than is there.
  std::string corrupt = bytes;
  for (size_t i = 2048; i < corrupt.size(); i += 7) corrupt[i] = char(0x5a);
  write_bytes(dir.file("corrupt.h5"), corrupt);
  EXPECT_THROW(read_session(dir.file("corrupt.h5")), core::InputError);
}

// Variants of a good file damaged by h5py, one per rule, with what the message must say.
const char* kDamageScript = R"PY(
import sys, shutil, h5py, numpy as np
good, out = sys.argv[1], sys.argv[2]
def variant(name, fn):
    p = out + "/" + name + ".h5"
    shutil.copy(good, p)
    with h5py.File(p, "r+") as f:
        fn(f)
def replace(path, make):
    def fn(f):
        data = make(f[path][()])
        del f[path]
        f[path] = data
    return fn
def attr(name, value):
    def fn(f):
        f.attrs[name] = value
    return fn
def delete(path):
    def fn(f):
        del f[path]
    return fn
def del_attr(name):
    def fn(f):
        del f.attrs[name]
    return fn
def visible_nan(f):
    v = f["markers/visible"][()]
    v[0, 0] = 1
    f["markers/visible"][...] = v
def time_back(f):
    t = f["time"][()]
    t[50] = t[40]
    f["time"][...] = t
variant("no_markers_group", delete("markers"))
variant("no_visible", delete("markers/visible"))
variant("no_time", delete("time"))
variant("no_imu", delete("imu"))
variant("p_W_2_coords", replace("markers/p_W", lambda a: a[:, :, :2].copy()))
variant("p_W_float64", replace("markers/p_W", lambda a: a.astype(np.float64)))
variant("p_W_short", replace("markers/p_W", lambda a: a[:-1].copy()))
variant("visible_int32", replace("markers/visible", lambda a: a.astype(np.int32)))
variant("visible_rank1", replace("markers/visible", lambda a: a.reshape(-1)))
variant("time_float32", replace("time", lambda a: a.astype(np.float32)))
variant("q_WS_frames", replace("imu/q_WS", lambda a: a[1:].copy()))
variant("truth_no_X_WH", delete("truth/X_WH"))
variant("fused_no_residual", delete("fused/residual"))
variant("pred_filled_cols", replace("pred/filled", lambda a: a[:, :2].copy()))
variant("version_3", attr("format_version", 3))
variant("version_half", attr("format_version", 1.5))
def huge_time(f):
    # Metadata claiming 8 GB of values in a file of kilobytes (no storage allocated).
    del f["time"]
    f.create_dataset("time", shape=(10**9,), dtype="f8")
variant("time_huge", huge_time)
variant("no_version", del_attr("format_version"))
variant("no_fps", del_attr("fps"))
variant("fps_string", attr("fps", "60"))
variant("subject_number", attr("subject", 5))
variant("hand_up", attr("hand", "up"))
variant("source_sim", attr("source", "sim"))
variant("marker_names_2", attr("marker_names", ["LEHAR", "LMIF"]))
variant("marker_names_dup", attr("marker_names", ["LEHAR", "LMIF", "LMIF"]))
variant("joint_names_3", attr("joint_names", ["a", "b", "c"]))
variant("sensor_names_1", attr("sensor_names", ["LeftHand"]))
variant("visible_but_nan", visible_nan)
variant("time_decreasing", time_back)
print("ok")
)PY";

TEST(SessionFile, EveryDamagedFileIsAnInputErrorNamingFileAndPath) {
  TempDir dir;
  write_session(dir.file("good.h5"), testing::make_fixture_session());
  core::write_text_file_atomic(dir.file("damage.py"), kDamageScript);
  const auto py = run_python(dir.file("damage.py"), dir.file("good.h5") + " " + dir.path());
  ASSERT_EQ(py.exit_code, 0) << py.output;

  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"no_markers_group", {"group /markers", "missing"}},
      {"no_visible", {"dataset /markers/visible", "missing"}},
      {"no_time", {"dataset /time", "missing"}},
      {"no_imu", {"group /imu", "missing"}},
      {"p_W_2_coords", {"/markers/p_W", "[2500, 3, 2]", "last dimension must be 3"}},
      {"p_W_float64", {"/markers/p_W", "expected float32, found float64"}},
      {"p_W_short", {"/markers/p_W", "2499 frames", "/time has 2500"}},
      {"visible_int32", {"/markers/visible", "expected uint8, found int32"}},
      {"visible_rank1", {"/markers/visible", "expected 2 dimensions"}},
      {"time_float32", {"/time", "expected float64, found float32"}},
      {"q_WS_frames", {"/imu/q_WS", "2499 frames"}},
      {"truth_no_X_WH", {"dataset /truth/X_WH", "missing"}},
      {"fused_no_residual", {"dataset /fused/residual", "missing"}},
      {"pred_filled_cols", {"/pred/filled", "marker_names lists 3"}},
      {"version_3", {"format_version", "version 3", "reads versions 1 to 2"}},
      {"version_half", {"format_version", "version 1.5"}},
      {"time_huge", {"dataset /time", "[1000000000]", "more values than a file of"}},
      {"no_version", {"not a fingertrack session", "format_version"}},
      {"no_fps", {"attribute fps", "missing"}},
      {"fps_string", {"attribute fps", "expected a number, found string"}},
      {"subject_number", {"attribute subject", "expected a string, found int64"}},
      {"hand_up", {"attribute hand", "'up'"}},
      {"source_sim", {"attribute source", "'sim'", "expected 'simulated' or 'recorded'"}},
      {"marker_names_2", {"/markers/p_W", "marker_names lists 2"}},
      {"marker_names_dup", {"marker_names", "'LMIF' appears more than once"}},
      {"joint_names_3", {"/truth/angles", "joint_names lists 3"}},
      {"sensor_names_1", {"/imu/q_WS", "sensor_names lists 1"}},
      {"visible_but_nan", {"/markers/p_W", "frame 0 marker LEHAR is visible"}},
      {"time_decreasing", {"/time", "frame 50", "must not decrease"}},
  };
  for (const auto& [name, parts] : cases) {
    SCOPED_TRACE(name);
    expect_read_error(dir.file(name + ".h5"), parts);
  }
}

TEST(SessionFile, InvalidSessionIsRefusedBeforeTouchingTheFile) {
  TempDir dir;
  const std::string path = dir.file("s.h5");
  Session bad = testing::make_fixture_session();
  bad.markers_visible[7] = 2;
  EXPECT_THROW(write_session(path, bad), core::InputError);
  EXPECT_FALSE(fs::exists(path));

  write_session(path, testing::make_fixture_session());
  const std::string before = read_bytes(path);
  try {
    write_session(path, bad);
    ADD_FAILURE() << "bad session written";
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr("/markers/visible"));
  }
  EXPECT_EQ(read_bytes(path), before);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(SessionFile, FailedWriteLeavesNothingUnderTheFinalName) {
  TempDir dir;
  const Session s = testing::make_fixture_session();
  // The folder does not exist: creating the temporary file fails.
  const std::string missing = dir.file("no/such/dir/s.h5");
  try {
    write_session(missing, s);
    ADD_FAILURE() << "wrote into a missing folder";
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(missing));
    EXPECT_THAT(e.what(), HasSubstr("cannot create"));
  }
  EXPECT_FALSE(fs::exists(missing));
  // The final name is a non-empty folder: the file is complete but the rename fails; the
  // temporary file is removed and the folder untouched.
  fs::create_directories(dir.file("taken"));
  core::write_text_file_atomic(dir.file("taken/keep.txt"), "x");
  EXPECT_THROW(write_session(dir.file("taken"), s), core::InputError);
  EXPECT_TRUE(fs::is_directory(dir.file("taken")));
  EXPECT_EQ(core::read_text_file(dir.file("taken/keep.txt")), "x");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(SessionFile, ThreadsWriteAndReadConcurrently) {
  // The simulator writes sessions from worker threads; errors must stay per thread too.
  TempDir dir;
  testing::FixtureOptions o;
  o.frames = 300;
  const Session s = testing::make_fixture_session(o);
  write_session(dir.file("whole.h5"), s);
  const std::string bytes = read_bytes(dir.file("whole.h5"));
  write_bytes(dir.file("cut.h5"), bytes.substr(0, bytes.size() / 2));
  std::vector<std::thread> threads;
  std::vector<int> ok(4, 0);
  for (int k = 0; k < 4; ++k) {
    threads.emplace_back([&, k] {
      for (int i = 0; i < 3; ++i) {
        const std::string p = dir.file("t" + std::to_string(k) + "_" + std::to_string(i) + ".h5");
        write_session(p, s);
        const Session r = read_session(p);
        bool thrown = false;
        try {
          read_session(dir.file("cut.h5"));
        } catch (const core::InputError& e) {
          thrown = std::string(e.what()).find("truncated file") != std::string::npos;
        }
        ok[k] += bit_equal(r.markers_p_W, s.markers_p_W) && bit_equal(r.fused_angles, s.fused_angles) && thrown;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(ok, std::vector<int>(4, 3));
}

// Version 2 strings are fixed length, which h5py hands back as bytes (numpy.bytes_ for a
// scalar, an "S" array for a list): readers decode them as UTF-8.
const char* kCheckScript = R"PY(
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
a = f.attrs
assert a["format_version"] == 2, a["format_version"]
def text(k):
    v = a[k]
    assert isinstance(v, bytes), (k, type(v))
    return v.decode("utf-8")
def texts(k):
    return [n.decode("utf-8") for n in a[k]]
for k in ["subject", "session", "hand", "source", "hand_model", "created_by"]:
    assert h5py.check_string_dtype(a.get_id(k).dtype).encoding == "utf-8", k
assert text("subject") == "S1" and text("session") == "S1_01" and text("hand") == "left"
assert text("source") == "simulated" and text("created_by") == "fingertrack test"
assert "\"quotes\"" in text("hand_model") and "\u00b0" in text("hand_model")
assert float(a["fps"]) == 60.0 and a["fps"].dtype == np.float64
assert texts("marker_names") == ["LEHAR", "LMIF", "LTHF"], a["marker_names"]
assert texts("sensor_names") == ["LeftHand", "LeftHandIndex1"]
assert texts("joint_names") == ["index1.x", "index1.y", "index1.z", "index2.y"]
T = 2500
expect = {"time": ((T,), np.float64), "markers/p_W": ((T, 3, 3), np.float32),
          "markers/visible": ((T, 3), np.uint8), "imu/q_WS": ((T, 2, 4), np.float32),
          "truth/angles": ((T, 4), np.float32), "truth/X_WH": ((T, 7), np.float32),
          "fused/angles": ((T, 4), np.float32), "fused/X_WH": ((T, 7), np.float32),
          "fused/valid": ((T,), np.uint8), "fused/residual": ((T, 2), np.float32),
          "pred/angles": ((T, 4), np.float32), "pred/X_WH": ((T, 7), np.float32),
          "pred/filled": ((T, 3), np.uint8)}
for path, (shape, dtype) in expect.items():
    d = f[path]
    assert d.shape == shape and d.dtype == dtype, (path, d.shape, d.dtype)
    assert d.chunks is not None and d.chunks[0] == 1024, (path, d.chunks)
    assert d.compression == "gzip" and d.compression_opts == 4 and d.shuffle and d.fletcher32, path
p, v = f["markers/p_W"][()], f["markers/visible"][()]
assert np.isnan(p[v == 0]).all() and np.isfinite(p[v == 1]).all()
assert v[0, 0] == 0 and v[3, 0] == 1
assert np.all(np.diff(f["time"][()]) >= 0)
q = f["imu/q_WS"][()]
assert np.allclose(np.linalg.norm(q, axis=2), 1, atol=1e-5)
assert f["fused/valid"][100] == 0 and np.isnan(f["fused/angles"][100]).all()
print("values", repr(float(p[3, 0, 0])), repr(float(f["time"][3])), repr(float(q[7, 1, 2])))
)PY";

TEST(SessionFile, PythonH5pyReadsWhatWeWrite) {
  TempDir dir;
  const Session s = testing::make_fixture_session();
  write_session(dir.file("s.h5"), s);
  core::write_text_file_atomic(dir.file("check.py"), kCheckScript);
  const auto py = run_python(dir.file("check.py"), dir.file("s.h5"));
  ASSERT_EQ(py.exit_code, 0) << py.output;
  // Python prints values with repr (shortest round-trip), so parse and compare exactly.
  std::istringstream is(py.output.substr(py.output.find("values")));
  std::string word;
  double p = 0, t = 0, q = 0;
  is >> word >> p >> t >> q;
  EXPECT_EQ(float(p), s.markers_p_W[(3 * 3 + 0) * 3 + 0]);
  EXPECT_EQ(t, s.time[3]);
  EXPECT_EQ(float(q), s.imu_q_WS[(7 * 2 + 1) * 4 + 2]);
}

const char* kWriteScript = R"PY(
import sys, h5py, numpy as np
T, M = 5, 2
with h5py.File(sys.argv[1], "w") as f:
    f.attrs["format_version"] = np.int32(1)
    for k, v in [("subject", "P7"), ("session", "P7_1"), ("hand", "right"), ("source", "recorded")]:
        f.attrs[k] = v
    f.attrs["fps"] = 100
    f.attrs["marker_names"] = np.array([b"hand_top", b"index_tip"], dtype="S12")
    f.attrs["sensor_names"] = np.array([], dtype="S1")
    f.attrs["joint_names"] = np.array([], dtype="S1")
    f["time"] = np.arange(T) / 100.0
    p = np.full((T, M, 3), np.nan, np.float32)
    v = np.zeros((T, M), np.uint8)
    p[:, 0] = [0.1, 0.2, 0.3]; v[:, 0] = 1
    f["markers/p_W"] = p
    f["markers/visible"] = v
)PY";

TEST(SessionFile, ReadsAMinimalFileWrittenByH5py) {
  TempDir dir;
  core::write_text_file_atomic(dir.file("write.py"), kWriteScript);
  const auto py = run_python(dir.file("write.py"), dir.file("py.h5"));
  ASSERT_EQ(py.exit_code, 0) << py.output;
  const Session s = read_session(dir.file("py.h5"));
  EXPECT_EQ(s.subject, "P7");
  EXPECT_EQ(s.hand, "right");
  EXPECT_EQ(s.fps, 100.0);
  EXPECT_EQ(s.marker_names, (std::vector<std::string>{"hand_top", "index_tip"}));
  EXPECT_EQ(s.num_sensors(), 0);
  EXPECT_EQ(s.num_frames, 5);
  EXPECT_EQ(s.markers_p_W[3 * 6 + 1], 0.2f);
  EXPECT_TRUE(s.hand_model.empty() && s.created_by.empty());
  EXPECT_FALSE(s.has_truth());
}

// A version 1 file as fingertrack wrote it before version 2: the same datasets, strings
// variable length (h5py stores str attributes that way), format_version 1.
const char* kToVersion1Script = R"PY(
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r+") as f:
    a = f.attrs
    for k in ["subject", "session", "hand", "source", "hand_model", "created_by"]:
        a[k] = a[k].decode("utf-8")
    for k in ["marker_names", "sensor_names", "joint_names"]:
        a.create(k, [n.decode("utf-8") for n in a[k]], dtype=h5py.string_dtype("utf-8"))
    a["format_version"] = np.int64(1)
    assert h5py.check_string_dtype(a.get_id("subject").dtype).length is None
    assert h5py.check_string_dtype(a.get_id("marker_names").dtype).length is None
print("ok")
)PY";

TEST(SessionFile, ReadsVersion1FilesWithVariableLengthStrings) {
  TempDir dir;
  Session s = testing::make_fixture_session();
  write_session(dir.file("v1.h5"), s);
  core::write_text_file_atomic(dir.file("to_v1.py"), kToVersion1Script);
  const auto py = run_python(dir.file("to_v1.py"), dir.file("v1.h5"));
  ASSERT_EQ(py.exit_code, 0) << py.output;
  const Session r = read_session(dir.file("v1.h5"));
  EXPECT_EQ(r.format_version, 1);
  s.format_version = 1;
  expect_same(s, r);
  // Written again, it becomes version 2 with the same contents.
  write_session(dir.file("v2.h5"), r);
  const Session r2 = read_session(dir.file("v2.h5"));
  Session upgraded = r;
  upgraded.format_version = kSessionFormatVersion;
  expect_same(upgraded, r2);
}

TEST(SessionFile, DamagedGlobalHeapOfAVersion1FileIsAnInputError) {
  // libhdf5 1.10 loops forever on a zeroed heap object and reads out of bounds on a wrong
  // object size; the reader checks the heap first.
  TempDir dir;
  write_session(dir.file("v1.h5"), testing::make_fixture_session());
  core::write_text_file_atomic(dir.file("to_v1.py"), kToVersion1Script);
  const auto py = run_python(dir.file("to_v1.py"), dir.file("v1.h5"));
  ASSERT_EQ(py.exit_code, 0) << py.output;
  const std::string good = read_bytes(dir.file("v1.h5"));
  const size_t at = good.find("GCOL\x01");
  ASSERT_NE(at, std::string::npos);
  std::string zeroed = good;
  std::fill(zeroed.begin() + long(at) + 16, zeroed.begin() + long(at) + 80, '\0');
  write_bytes(dir.file("zeroed.h5"), zeroed);
  expect_read_error(dir.file("zeroed.h5"), {"global heap at byte " + std::to_string(at), "format version 1", "overruns"});
  std::string oversized = good;
  oversized[at + 16 + 8 + 5] = '\x7f';  // the first object's size, little-endian byte 5
  write_bytes(dir.file("oversized.h5"), oversized);
  expect_read_error(dir.file("oversized.h5"), {"global heap at byte", "object size"});
}

TEST(SessionFile, ObjectHeadersCarryNoTimesSoSameSessionGivesSameBytes) {
  // Version 2 object headers ("OHDR", version 2) store times when flag bit 5 is set.
  TempDir dir;
  write_session(dir.file("s.h5"), testing::make_fixture_session());
  const std::string bytes = read_bytes(dir.file("s.h5"));
  int headers = 0;
  for (size_t at = bytes.find("OHDR\x02"); at != std::string::npos; at = bytes.find("OHDR\x02", at + 1)) {
    ++headers;
    EXPECT_EQ(uint8_t(bytes[at + 5]) & 0x20, 0) << "object header at byte " << at;
  }
  EXPECT_GE(headers, 5);  // root, groups, datasets
}

TEST(SessionFile, LongTextAndEmptyStringsRoundTrip) {
  // A hand model text beyond the 64 KB of a compact attribute; empty provenance strings.
  TempDir dir;
  Session s = testing::make_fixture_session();
  s.hand_model = std::string(200000, 'x') + "\n# \u00b0 end";
  s.created_by.clear();
  write_session(dir.file("s.h5"), s);
  const Session r = read_session(dir.file("s.h5"));
  EXPECT_EQ(r.hand_model, s.hand_model);
  EXPECT_EQ(r.created_by, "");
}

TEST(SessionSource, ParsesWhatToStringWrites) {
  for (SessionSource s : {SessionSource::kSimulated, SessionSource::kRecorded})
    EXPECT_EQ(parse_session_source(to_string(s), "x"), s);
  EXPECT_STREQ(to_string(SessionSource::kRecorded), "recorded");
  try {
    parse_session_source("Simulated", "--source");
    ADD_FAILURE() << "parsed";
  } catch (const core::InputError& e) {
    EXPECT_STREQ(e.what(), "--source: 'Simulated', expected 'simulated' or 'recorded'");
  }
}

TEST(SessionFile, StringWithNulIsRefusedBeforeWriting) {
  TempDir dir;
  Session s = testing::make_fixture_session();
  s.subject = std::string("S1\0x", 4);
  try {
    write_session(dir.file("s.h5"), s);
    ADD_FAILURE() << "NUL written";
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("attribute subject holds a NUL byte"));
  }
  EXPECT_FALSE(fs::exists(dir.file("s.h5")));
}

}  // namespace
}  // namespace fingertrack::io
