// Damaged-file corpus check (scripts/damaged_files.sh runs it; ctest on a small corpus).
// Writes COUNT randomly damaged copies of the given session files and describes each the
// way `fingertrack inspect` does (describe_path), each in a forked child under a time limit:
// a run must end by itself, without a signal, within the limit, either describing the file
// or with an InputError. With --cli, every --cli-every-th copy also goes through the real
// `fingertrack inspect` (fork + exec), whose stderr must be one "fingertrack: error:" line.
// In-process children, because the command's own start (loading libtorch) takes seconds on
// a busy machine, which would make 1000 runs take an hour and blur the time limit.
//
// Damage kinds, in turn: 20 random bytes changed, truncation at a random length, a zeroed
// block (1 B to 4 KiB at a random offset), 1 random byte changed, 200 random bytes changed
// in the first 4 KiB (superblock and root object header). Deterministic for a given seed.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "fingertrack/core/error.h"
#include "fingertrack/io/describe.h"
#include "fingertrack/io/session.h"
#include "session_fixture.h"

namespace fs = std::filesystem;
using namespace fingertrack;

namespace {

const char* kKinds[] = {"bytes20", "truncate", "zeroblock", "byte1", "head200"};

std::string read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

std::string damage(std::string b, const std::string& kind, std::mt19937_64& rng) {
  auto at = [&](size_t n) { return size_t(rng() % n); };
  const size_t n = b.size();
  if (kind == "bytes20") {
    for (int i = 0; i < 20; ++i) b[at(n)] = char(rng() & 0xff);
  } else if (kind == "truncate") {
    b.resize(at(n));
  } else if (kind == "zeroblock") {
    const size_t from = at(n), len = 1 + at(4096);
    for (size_t i = from; i < std::min(n, from + len); ++i) b[i] = 0;
  } else if (kind == "byte1") {
    b[at(n)] = char(rng() & 0xff);
  } else {
    for (int i = 0; i < 200; ++i) b[at(std::min<size_t>(n, 4096))] = char(rng() & 0xff);
  }
  return b;
}

struct Outcome {
  enum Kind { kDescribed, kInputError, kOtherError, kCrash, kHang } kind = kDescribed;
  int signal = 0;
  std::string message;
  double seconds = 0.0;
};

// Waits for `pid` at most `timeout_s`, killing it after; reads the child's message pipe.
Outcome wait_child(pid_t pid, int pipe_fd, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  Outcome o;
  int status = 0;
  bool killed = false;
  while (true) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (el > timeout_s && !killed) {
      kill(pid, SIGKILL);
      killed = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  char buf[4096];
  ssize_t k;
  while ((k = read(pipe_fd, buf, sizeof buf)) > 0) o.message.append(buf, size_t(k));
  close(pipe_fd);
  if (killed) {
    o.kind = Outcome::kHang;
  } else if (WIFSIGNALED(status)) {
    o.kind = Outcome::kCrash;
    o.signal = WTERMSIG(status);
  } else {
    const int code = WEXITSTATUS(status);
    o.kind = code == 0 ? Outcome::kDescribed : code == 1 ? Outcome::kInputError : Outcome::kOtherError;
  }
  return o;
}

// describe_path in a child; the child writes the would-be error line into the pipe.
Outcome run_in_process(const std::string& file, double timeout_s) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    int code = 0;
    std::string msg;
    try {
      io::DescribeOptions o;
      o.path = file;
      std::ostringstream sink;
      io::describe_path(o, sink);
    } catch (const core::InputError& e) {
      code = 1;
      msg = "fingertrack: error: " + core::one_line_message(e.what()) + "\n";
    } catch (const std::exception& e) {
      code = 2;
      msg = "fingertrack: error: " + core::one_line_message(e.what()) + "\n";
    }
    if (!msg.empty() && write(fds[1], msg.data(), msg.size()) < 0) code = 3;
    _exit(code);
  }
  close(fds[1]);
  if (pid < 0) throw std::runtime_error("fork failed");
  return wait_child(pid, fds[0], timeout_s);
}

// `cli inspect file`, stdout to /dev/null, stderr into the pipe.
Outcome run_cli(const std::string& cli, const std::string& file, double timeout_s) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    const int devnull = open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    dup2(fds[1], 2);
    execl(cli.c_str(), cli.c_str(), "inspect", file.c_str(), (char*)nullptr);
    _exit(127);
  }
  close(fds[1]);
  if (pid < 0) throw std::runtime_error("fork failed");
  Outcome o = wait_child(pid, fds[0], timeout_s);
  // The command's contract: exit 1 with exactly one "fingertrack: error: " line.
  if (o.kind == Outcome::kInputError &&
      (o.message.rfind("fingertrack: error: ", 0) != 0 || o.message.find('\n') != o.message.size() - 1))
    o.kind = Outcome::kOtherError;
  return o;
}

struct Tally {
  int described = 0, input_errors = 0, other = 0, crashes = 0, hangs = 0;
  double slowest_s = 0.0;
  void add(const Outcome& o) {
    described += o.kind == Outcome::kDescribed;
    input_errors += o.kind == Outcome::kInputError;
    other += o.kind == Outcome::kOtherError;
    crashes += o.kind == Outcome::kCrash;
    hangs += o.kind == Outcome::kHang;
    slowest_s = std::max(slowest_s, o.seconds);
  }
  bool clean() const { return other == 0 && crashes == 0 && hangs == 0; }
  std::string line(double timeout_s) const {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "described %d, one-line errors %d, crashes %d, hangs (> %g s) %d, other %d; slowest %.2f s",
                  described, input_errors, crashes, timeout_s, hangs, other, slowest_s);
    return buf;
  }
};

const char* kind_name(const Outcome& o) {
  switch (o.kind) {
    case Outcome::kDescribed: return "described";
    case Outcome::kInputError: return "error";
    case Outcome::kOtherError: return "OTHER";
    case Outcome::kCrash: return "CRASH";
    case Outcome::kHang: return "HANG";
  }
  return "?";
}

// The error's reason without the file name, for the histogram of reasons.
std::string reason(const std::string& message, const std::string& file) {
  std::string m = message;
  const size_t p = m.find(file);
  if (p != std::string::npos) m.erase(p, file.size());
  if (!m.empty() && m.back() == '\n') m.pop_back();
  return m.substr(0, 110);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Damaged session files: inspect must neither crash nor hang"};
  std::vector<std::string> sources;
  std::string out, cli;
  int count = 1000, cli_every = 50;
  uint64_t seed = 1;
  double timeout_s = 30.0;
  bool fixture = false;
  app.add_option("sessions", sources, "Good session files to damage");
  app.add_option("--out", out, "Folder for the damaged copies and the log")->required();
  app.add_option("--count", count, "Damaged copies")->capture_default_str();
  app.add_option("--seed", seed, "Random seed")->capture_default_str();
  app.add_option("--timeout", timeout_s, "Seconds a run may take")->capture_default_str();
  app.add_flag("--fixture", fixture, "Also damage a session with every group (truth, fused, pred)");
  app.add_option("--cli", cli, "fingertrack executable: also run `inspect` through it");
  app.add_option("--cli-every", cli_every, "Run the command on every k-th copy")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  try {
    fs::remove_all(out + "/corpus");
    fs::create_directories(out + "/corpus");
    if (fixture) {
      testing::FixtureOptions fo;
      fo.frames = 1500;
      io::write_session(out + "/fixture_all_groups.h5", testing::make_fixture_session(fo));
      sources.push_back(out + "/fixture_all_groups.h5");
    }
    if (sources.empty() || count <= 0 || cli_every <= 0 || !(timeout_s > 0)) {
      std::fprintf(stderr, "damaged_files: give session files (or --fixture), --count > 0, --timeout > 0\n");
      return 2;
    }
    std::vector<std::string> good;
    for (const auto& s : sources) {
      const Outcome o = run_in_process(s, timeout_s);
      if (o.kind != Outcome::kDescribed) {
        std::fprintf(stderr, "damaged_files: %s is not a good session to start from: %s", s.c_str(),
                     o.message.c_str());
        return 2;
      }
      good.push_back(read_bytes(s));
    }

    std::mt19937_64 rng(seed);
    Tally in_process, command;
    std::map<std::string, int> reasons;
    std::ofstream log(out + "/log.txt");
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < count; ++i) {
      const std::string kind = kKinds[i % 5];
      const size_t k = size_t(i) % good.size();
      char name[64];
      std::snprintf(name, sizeof name, "/corpus/damaged_%05d.h5", i);
      const std::string file = out + name;
      {
        std::ofstream f(file, std::ios::binary);
        f << damage(good[k], kind, rng);
      }
      const Outcome o = run_in_process(file, timeout_s);
      in_process.add(o);
      if (o.kind == Outcome::kInputError) ++reasons[reason(o.message, file)];
      log << name + 1 << ' ' << fs::path(sources[k]).filename().string() << ' ' << kind << ' '
          << kind_name(o) << (o.signal ? " signal " + std::to_string(o.signal) : "") << ' '
          << o.seconds << "s " << o.message << (o.message.empty() || o.message.back() != '\n' ? "\n" : "");
      if (!cli.empty() && i % cli_every == 0) {
        const Outcome c = run_cli(cli, file, timeout_s);
        command.add(c);
        log << "  cli: " << kind_name(c) << (c.signal ? " signal " + std::to_string(c.signal) : "") << ' '
            << c.seconds << "s " << c.message << (c.message.empty() || c.message.back() != '\n' ? "\n" : "");
      }
    }
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("damaged files: %d (from %zu sessions, seed %llu), %.1f s\n", count, good.size(),
                (unsigned long long)seed, total);
    std::printf("  describe_path (in-process, forked): %s\n", in_process.line(timeout_s).c_str());
    if (!cli.empty())
      std::printf("  fingertrack inspect (every %d-th): %d runs, %s\n", cli_every,
                  command.described + command.input_errors + command.other + command.crashes + command.hangs,
                  command.line(timeout_s).c_str());
    std::vector<std::pair<int, std::string>> top;
    for (const auto& [r, n] : reasons) top.push_back({n, r});
    std::sort(top.rbegin(), top.rend());
    std::printf("  most frequent errors:\n");
    for (size_t i = 0; i < std::min<size_t>(top.size(), 6); ++i) std::printf("    %4d %s\n", top[i].first, top[i].second.c_str());
    std::printf("  log: %s/log.txt\n", out.c_str());
    return in_process.clean() && command.clean() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "damaged_files: %s\n", e.what());
    return 2;
  }
}
