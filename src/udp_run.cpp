#include "src/udp_run.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <optional>
#include <fstream>
#include <random>
#include <thread>

#include <fmt/format.h>

#include "src/output_file.hpp"
#include "src/rig_records.hpp"

namespace nmpc {
namespace fs = std::filesystem;

std::string ProgramFolder() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : self.parent_path().string();
}

namespace {

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Starts `argv` with stdout to `stdout_fd` (or the log) and stderr to `log`.
pid_t Spawn(std::vector<std::string> argv, const fs::path& log, int stdout_fd) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (stdout_fd >= 0) {
    posix_spawn_file_actions_adddup2(&actions, stdout_fd, STDOUT_FILENO);
  } else {
    posix_spawn_file_actions_adddup2(&actions, STDERR_FILENO, STDOUT_FILENO);
  }
  std::vector<char*> args;
  for (std::string& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  pid_t pid = 0;
  const int err = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (err != 0) throw ToolError(fmt::format("cannot run {} ({})", argv[0], std::strerror(err)));
  return pid;
}

// The exit status, waiting at most `timeout_s`; then SIGTERM, and SIGKILL
// a second later. -1 when it had to be killed. `every_poll` (optional)
// runs at each 10 ms poll.
int WaitFor(pid_t pid, double timeout_s, const std::function<void()>& every_poll = {}) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  int status = 0;
  bool termed = false;
  auto kill_at = until + std::chrono::seconds(1);
  for (;;) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) return -1;
    const auto now = std::chrono::steady_clock::now();
    if (!termed && now > until) {
      kill(pid, SIGTERM);
      termed = true;
    } else if (termed && now > kill_at) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -1;
    }
    if (every_poll) every_poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (termed) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The emulator's first line: "rig-emulator: listening on A.B.C.D:PORT".
std::string ReadListeningLine(int fd, double timeout_s) {
  std::string line;
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (line.find('\n') == std::string::npos && std::chrono::steady_clock::now() < until) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 50) <= 0) continue;
    char c[256];
    const ssize_t n = read(fd, c, sizeof c);
    if (n <= 0) break;
    line.append(c, static_cast<size_t>(n));
  }
  return line.substr(0, line.find('\n'));
}

// The board time of a frames.csv row (its second field), if the row has one.
std::optional<std::uint64_t> BoardTimeOfRow(const std::string& row) {
  const size_t a = row.find(',');
  if (a == std::string::npos) return std::nullopt;
  const char* begin = row.c_str() + a + 1;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(begin, &end, 10);
  if (end == begin || *end != ',') return std::nullopt;
  return static_cast<std::uint64_t>(v);
}

// How far the controller's run has got, from the frames.csv it writes as it
// goes (its writer thread flushes it; this reads only the file's first row
// and its tail, never the controller's memory): board time from the first
// row to the last complete one, over the duration.
class RunProgress {
 public:
  RunProgress(fs::path frames_csv, double duration_s) : path_(std::move(frames_csv)), duration_s_(duration_s) {}
  std::optional<double> Read() {
    std::ifstream in(path_, std::ios::binary);
    if (!in) return std::nullopt;
    if (!first_us_) {
      std::string header, row;
      if (!std::getline(in, header) || !std::getline(in, row) || in.eof()) return std::nullopt;
      first_us_ = BoardTimeOfRow(row);
      if (!first_us_) return std::nullopt;
    }
    in.clear();
    in.seekg(0, std::ios::end);
    const std::streamoff size = in.tellg();
    const std::streamoff from = std::max<std::streamoff>(0, size - 4096);
    in.seekg(from);
    std::string tail(static_cast<size_t>(size - from), '\0');
    in.read(tail.data(), static_cast<std::streamsize>(tail.size()));
    const size_t last_end = tail.rfind('\n');
    if (last_end == std::string::npos || last_end == 0) return std::nullopt;
    const size_t last_begin = tail.rfind('\n', last_end - 1);
    if (last_begin == std::string::npos) return std::nullopt;
    const std::optional<std::uint64_t> t = BoardTimeOfRow(tail.substr(last_begin + 1, last_end - last_begin - 1));
    if (!t || *t < *first_us_) return std::nullopt;
    return std::min(1.0, static_cast<double>(*t - *first_us_) * 1e-6 / duration_s_);
  }

 private:
  fs::path path_;
  double duration_s_;
  std::optional<std::uint64_t> first_us_;
};

}  // namespace

RunOutcome RunScenarioOverUdp(const Scenario& sc, const std::string& out_dir, const RunExtras& extras,
                              const ProgressFn& progress) {
  const fs::path target(out_dir);
  std::random_device rd;
  const fs::path work = (target.has_parent_path() ? target.parent_path() : fs::path(".")) /
                        fmt::format(".{}.udp-{:08x}", target.filename().string(), rd());
  try {
    fs::create_directories(work);
  } catch (const fs::filesystem_error& e) {
    throw InputError({out_dir, 0, 0}, "cannot create the run folder: " + e.code().message());
  }
  struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  } cleanup{work};
  // Both programs read the resolved scenario: --set overrides included.
  const fs::path scenario = work / "scenario.yaml";
  try {
    WriteTextFile(scenario.string(), ResolvedScenarioYaml(sc));
  } catch (const WriteError& e) {
    throw InputError({out_dir, 0, 0}, "cannot write the run folder: scenario.yaml: " + e.reason());
  }
  const std::string bin = ProgramFolder();
  const std::string duration = fmt::format("{}", sc.duration_s);
  // One core each when there are two: the emulator's ticks and the
  // controller's steps do not queue behind each other. With
  // link.keep_cpus_awake each keeps its core from halting between ticks and
  // frames; with one CPU, the controller's spinner keeps it.
  const bool pin = std::thread::hardware_concurrency() >= 2;
  std::vector<std::string> emulator_cpu, controller_cpu;
  if (pin) {
    emulator_cpu = {"--cpu", "0"};
    controller_cpu = {"--cpu", "1"};
    if (sc.keep_cpus_awake) {
      emulator_cpu.push_back("--keep-cpu-awake");
      controller_cpu.push_back("--keep-cpu-awake");
    }
  } else if (sc.keep_cpus_awake) {
    controller_cpu = {"--cpu", "0", "--keep-cpu-awake"};
  }

  int pipe_fds[2];
  if (pipe2(pipe_fds, O_CLOEXEC) != 0) throw ToolError(fmt::format("pipe: {}", std::strerror(errno)));
  const fs::path emulator_log = work / "emulator.log", controller_log = work / "controller.log";
  std::vector<std::string> emulator_args = {bin + "/rig-emulator", "--scenario", scenario.string(), "--port", "0",
                                            "--out", (work / "emulator").string(), "--duration", duration,
                                            "--idle-timeout", "10"};
  emulator_args.insert(emulator_args.end(), emulator_cpu.begin(), emulator_cpu.end());
  const pid_t emulator = Spawn(emulator_args, emulator_log, pipe_fds[1]);
  close(pipe_fds[1]);
  const std::string line = ReadListeningLine(pipe_fds[0], 10.0);
  close(pipe_fds[0]);
  const size_t colon = line.rfind(':');
  if (line.rfind("rig-emulator: listening on ", 0) != 0 || colon == std::string::npos) {
    kill(emulator, SIGTERM);
    WaitFor(emulator, 2.0);
    throw ToolError("rig-emulator did not start:\n" + Slurp(emulator_log));
  }
  const std::string device = "udp://127.0.0.1:" + line.substr(colon + 1);
  std::vector<std::string> controller_args = {bin + "/nmpc-controller", "--device", device, "--parameters",
                                              sc.parameters_file, "--config", scenario.string(), "--duration",
                                              duration, "--out", (work / "controller").string(), "--no-figures",
                                              // the scenario's deadline, 0 (none) included
                                              "--step-deadline", fmt::format("{:.17g}", sc.controller.step_deadline_s)};
  controller_args.insert(controller_args.end(), controller_cpu.begin(), controller_cpu.end());
  const pid_t controller = Spawn(controller_args, controller_log, -1);
  RunProgress run_progress(work / "controller.frames.csv", sc.duration_s);
  auto next_read = std::chrono::steady_clock::now();
  double shown = -1.0;
  const auto show_progress = [&] {
    if (!progress || std::chrono::steady_clock::now() < next_read) return;
    next_read += std::chrono::milliseconds(200);
    const std::optional<double> f = run_progress.Read();
    // Below 1 until the run folder is written: the bar ends there.
    if (f && *f > shown && *f < 1.0) progress(shown = *f);
  };
  const int controller_status = WaitFor(controller, sc.duration_s + 60.0, show_progress);
  const int emulator_status = WaitFor(emulator, 5.0);
  if (controller_status != 0 || emulator_status != 0) {
    throw ToolError(fmt::format("the UDP run failed (nmpc-controller exit {}, rig-emulator exit {}):\n{}{}",
                                controller_status, emulator_status, Slurp(controller_log), Slurp(emulator_log)));
  }

  if (progress) progress(1.0);
  const std::vector<TruthRecord> truth = ReadTruthCsv((work / "emulator" / "truth.csv").string());
  const std::vector<FrameRecord> frames = ReadFramesCsv((work / "controller" / "frames.csv").string());
  const std::vector<LoopSample> rows = MergeRecords(truth, frames, sc.events);
  std::ifstream controller_summary(work / "controller" / "summary.json");
  std::ifstream emulator_report(work / "emulator" / "emulator.json");
  const nlohmann::json c = nlohmann::json::parse(controller_summary);
  nlohmann::json extra = {{"transport", "udp"}, {"emulator", nlohmann::json::parse(emulator_report)}};
  for (const char* key : {"deadline_monitor", "loop_counters", "link_counters", "ring", "controller_counters",
                          "board_info", "end"}) {
    if (c.contains(key)) extra[std::string("controller_") + key] = c[key];
  }
  extra["controller_counters"] = c.value("controller_counters", nlohmann::json::object());
  extra.erase("controller_controller_counters");
  return WriteRunFolder(sc, rows, extra, out_dir, extras, [&](const std::string& dir) {
    // The controller's horizon (the join keeps no predictions) and both
    // programs' own folders and logs.
    fs::copy_file(work / "controller" / "horizon.csv", fs::path(dir) / "horizon.csv",
                  fs::copy_options::overwrite_existing);
    fs::copy(work / "controller", fs::path(dir) / "controller", fs::copy_options::recursive);
    fs::copy(work / "emulator", fs::path(dir) / "emulator", fs::copy_options::recursive);
    fs::copy_file(controller_log, fs::path(dir) / "controller" / "stderr.log");
    fs::copy_file(emulator_log, fs::path(dir) / "emulator" / "stderr.log");
  });
}

}  // namespace nmpc
