// The testbench program as a user meets it: exit status 0/1/2/3, precise
// messages for bad files (each file in tests/scenarios/bad/ states the
// message it must produce on its first line), no run folder on bad input,
// and byte-identical logs for the same scenario and seed. Under pressure
// (a file-size limit, a full or read-only file system, a folder that cannot
// be made) testbench, nmpc-controller and rig-emulator say so, exit 2 and
// leave nothing that looks like a complete run.

#include <gtest/gtest.h>

#include <sched.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <new>
#include <stdexcept>
#include <optional>
#include <string>
#include <vector>

#include "plant/input_error.hpp"
#include "render/gl_context.hpp"
#include "src/exit_status.hpp"
#include "src/run_scenario.hpp"
#include "tests/src/cli_support.hpp"

namespace {

namespace fs = std::filesystem;

using Result = nmpc::test::CommandResult;
using nmpc::test::Slurp;

Result RunTestbench(const std::string& args) { return nmpc::test::RunCommand(TESTBENCH_BINARY, args); }

fs::path Scratch(const std::string& name) { return nmpc::test::FreshFolder("testbench_cli_" + name); }

TEST(TestbenchCli, HelpExitsZero) {
  const Result r = RunTestbench("run --help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.output.find("--set"), std::string::npos);
}

TEST(TestbenchCli, HelpStatesTheExitStatuses) {
  const Result r = RunTestbench("--help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.output.find("2 bad input"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("3 internal error"), std::string::npos) << r.output;
}

// Bad input is what the user can put right; any other exception is the
// program's fault. No command-line input honestly provokes the latter, so
// the mapping is checked directly.
TEST(TestbenchCli, ExceptionsMapToBadInputOrInternalError) {
  struct Case {
    std::exception_ptr error;
    int status;
    const char* message;
  } cases[] = {
      {std::make_exception_ptr(nmpc::InputError({"s.yaml", 3, 7}, "unknown key 'x'")), 2, "s.yaml:3:7: unknown key 'x'"},
      {std::make_exception_ptr(nmpc::RenderError("render: no OpenGL 4.5 core context")), 2,
       "testbench: render: no OpenGL 4.5 core context"},
      {std::make_exception_ptr(nmpc::ToolError("figures failed (scripts/plot_run.py, exit status 1):\nNo module")), 2,
       "testbench: error: figures failed (scripts/plot_run.py, exit status 1):\nNo module"},
      {std::make_exception_ptr(std::logic_error("vector::_M_range_check")), 3,
       "testbench: internal error: vector::_M_range_check"},
      {std::make_exception_ptr(std::bad_alloc()), 3, "testbench: internal error: std::bad_alloc"},
      {std::make_exception_ptr(42), 3, "testbench: internal error: an exception of unknown type"},
  };
  for (const Case& c : cases) {
    const nmpc::ErrorReport r = nmpc::ReportError(c.error);
    EXPECT_EQ(r.status, c.status) << c.message;
    EXPECT_EQ(r.message, c.message);
  }
}

// --out under a regular file: no folder can be made there. That is the
// user's input, exit 2, with the folder named.
TEST(TestbenchCli, RunFolderThatCannotBeMadeIsBadInput) {
  const fs::path dir = Scratch("unwritable");
  std::ofstream(dir / "file") << "not a folder\n";
  const std::string out = (dir / "file" / "run").string();
  const Result r = RunTestbench("run scenarios/reference_swing_up.yaml --no-figures --set duration_s=0.1 --out " + out);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find(out + ": cannot create the run folder: Not a directory"), std::string::npos) << r.output;
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(TestbenchCli, BadFilesGiveFileLineColumnExitTwoAndNoRunFolder) {
  int files = 0;
  for (const auto& entry : fs::directory_iterator("tests/scenarios/bad")) {
    if (entry.path().extension() != ".yaml") continue;
    ++files;
    std::string first;
    std::ifstream in(entry.path());
    std::getline(in, first);
    ASSERT_EQ(first.rfind("# expect: ", 0), 0u) << entry.path();
    const std::string expected = first.substr(10);
    const fs::path dir = Scratch(entry.path().stem().string());
    const Result r = RunTestbench("run " + entry.path().string() + " --out " + (dir / "run").string());
    EXPECT_EQ(r.code, 2) << entry.path() << "\n" << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos)
        << entry.path() << "\n  got: " << r.output << "  wanted: " << expected;
    EXPECT_FALSE(fs::exists(dir / "run")) << entry.path();
    EXPECT_TRUE(fs::is_empty(dir)) << "something was left in " << dir;  // no temporary folder either
  }
  EXPECT_GE(files, 15);
}

TEST(TestbenchCli, BadSetOverrideNamesTheOverride) {
  const fs::path dir = Scratch("bad_set");
  const Result r = RunTestbench("run scenarios/tip_disturbance.yaml --out " + (dir / "run").string() +
                       " --set controller.horizon=0");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--set controller.horizon=0: 'controller.horizon' = 0 is out of range"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir / "run"));
}

TEST(TestbenchCli, FailingExpectationExitsOneAndStillWritesTheRun) {
  const fs::path dir = Scratch("failing");
  const Result r = RunTestbench("run scenarios/tip_disturbance.yaml --no-figures --out " + (dir / "run").string() +
                       " --set duration_s=2 --set expect.max_abs_p=0.0001");
  EXPECT_EQ(r.code, 1) << r.output;
  const std::string summary = Slurp(dir / "run" / "summary.json");
  EXPECT_NE(summary.find("\"pass\": false"), std::string::npos);
}

TEST(TestbenchCli, SameScenarioAndSeedGiveByteIdenticalLogs) {
  const fs::path dir = Scratch("determinism");
  const std::string common = "run scenarios/latency.yaml --no-figures --set duration_s=3 --out ";
  ASSERT_LE(RunTestbench(common + (dir / "a").string()).code, 1);
  ASSERT_LE(RunTestbench(common + (dir / "b").string()).code, 1);
  const std::string a = Slurp(dir / "a" / "log.csv");
  ASSERT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == Slurp(dir / "b" / "log.csv")) << "log.csv differs between identical runs";
  // The resolved scenario written into the run folder reproduces the run.
  ASSERT_LE(RunTestbench("run " + (dir / "a" / "scenario.yaml").string() + " --no-figures --out " + (dir / "c").string()).code, 1);
  EXPECT_TRUE(a == Slurp(dir / "c" / "log.csv")) << "the resolved scenario does not reproduce the run";
  // A different seed draws other latencies: the log changes.
  ASSERT_LE(RunTestbench(common + (dir / "d").string() + " --set seed=8").code, 1);
  EXPECT_FALSE(a == Slurp(dir / "d" / "log.csv"));
}

// The commit in summary.json is the one the sources are at (looked up at
// build time, so a build after new commits does not name an old one).
TEST(TestbenchCli, SummaryNamesTheCommitOfTheSources) {
  FILE* git = popen("git rev-parse --short HEAD 2>/dev/null", "r");
  ASSERT_NE(git, nullptr);
  char buf[64] = {};
  const bool read = fgets(buf, sizeof buf, git) != nullptr;
  const int status = pclose(git);
  if (!read || status != 0) GTEST_SKIP() << "not a git checkout";
  std::string head(buf);
  while (!head.empty() && (head.back() == '\n' || head.back() == '\r')) head.pop_back();

  const fs::path dir = Scratch("commit");
  const Result r =
      RunTestbench("run scenarios/tip_disturbance.yaml --set duration_s=2 --no-figures --out " + (dir / "run").string());
  ASSERT_LE(r.code, 1) << r.output;
  const std::string summary = Slurp(dir / "run" / "summary.json");
  const std::string key = "\"commit\": \"";
  const size_t at = summary.find(key);
  ASSERT_NE(at, std::string::npos) << summary;
  const std::string commit = summary.substr(at + key.size(), summary.find('"', at + key.size()) - at - key.size());
  EXPECT_TRUE(commit == head || commit == head + "-dirty")
      << "summary.json names " << commit << ", the sources are at " << head << " (rebuild after committing)";
}

TEST(TestbenchCli, RunFolderHasEverythingItPromises) {
  const fs::path dir = Scratch("folder");
  const Result r = RunTestbench("run scenarios/tip_disturbance.yaml --set duration_s=2 --out " + (dir / "run").string());
  ASSERT_LE(r.code, 1) << r.output;
  for (const char* f : {"log.csv", "timing.csv", "summary.json", "scenario.yaml", "parameters.yaml",
                        "response.png", "timing.png"}) {
    EXPECT_TRUE(fs::is_regular_file(dir / "run" / f)) << f;
  }
  const std::string png = Slurp(dir / "run" / "response.png");
  EXPECT_EQ(png.substr(1, 3), "PNG");
}

// The plotting script gets the run folder as an argument of its own, not
// through a shell: quotes, spaces and $(...) in the path reach it as they are.
TEST(TestbenchCli, FiguresAreDrawnWhateverTheFolderIsCalled) {
  const fs::path dir = Scratch("odd_name") / "it's a $(run) `x`";
  fs::create_directories(dir);
  std::string quoted = "'";
  for (char c : (dir / "run").string()) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  quoted += "'";
  const Result r = RunTestbench("run scenarios/tip_disturbance.yaml --set duration_s=1 --out " + quoted);
  ASSERT_LE(r.code, 1) << r.output;
  EXPECT_EQ(Slurp(dir / "run" / "response.png").substr(1, 3), "PNG") << r.output;
  EXPECT_EQ(Slurp(dir / "run" / "timing.png").substr(1, 3), "PNG") << r.output;
  EXPECT_FALSE(fs::exists(dir / "run" / "plot.log"));
}

// Runs `argv` with its output (stdout and stderr) captured, SIGXFSZ
// ignored and, when given, a limit on the size of any file it writes
// (RLIMIT_FSIZE, bytes).
Result RunProgram(const std::vector<std::string>& argv, std::optional<rlim_t> file_size_limit = std::nullopt) {
  int fds[2];
  if (pipe(fds) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    dup2(fds[1], STDOUT_FILENO);
    dup2(fds[1], STDERR_FILENO);
    std::signal(SIGXFSZ, SIG_IGN);  // stays ignored across exec: writes fail with EFBIG instead
    if (file_size_limit) {
      const rlimit limit{*file_size_limit, *file_size_limit};
      if (setrlimit(RLIMIT_FSIZE, &limit) != 0) _exit(120);
    }
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(121);
  }
  close(fds[1]);
  Result r;
  char buf[4096];
  ssize_t n;
  while ((n = read(fds[0], buf, sizeof buf)) > 0) r.output.append(buf, static_cast<size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::vector<std::string> Entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::vector<std::string> TestbenchRun(const fs::path& out) {
  return {TESTBENCH_BINARY, "run", "scenarios/swing_up.yaml", "--no-figures", "--set", "duration_s=0.5",
          "--out", out.string()};
}

// Every limit below the largest file's size fails that run with exit 2, a
// message naming the folder and the reason, and nothing left behind; the
// largest file's size itself is enough, and gives the same log.csv.
TEST(TestbenchCli, FileSizeLimitIsReportedAndLeavesNothing) {
  const fs::path dir = Scratch("size_limit");
  const Result free_run = RunProgram(TestbenchRun(dir / "free"));
  ASSERT_LE(free_run.code, 1) << free_run.output;
  rlim_t largest = 0;
  for (const auto& e : fs::directory_iterator(dir / "free")) largest = std::max<rlim_t>(largest, fs::file_size(e));
  ASSERT_GT(largest, 10000u);
  const fs::path out = dir / "run";
  for (const rlim_t limit : {rlim_t{0}, rlim_t{1000}, largest / 2, largest - 1}) {
    const Result r = RunProgram(TestbenchRun(out), limit);
    EXPECT_EQ(r.code, 2) << "limit " << limit << "\n" << r.output;
    EXPECT_NE(r.output.find(out.string() + ": cannot write the run folder: "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(": File too large"), std::string::npos) << r.output;
    EXPECT_EQ(Entries(dir), std::vector<std::string>{"free"}) << "limit " << limit;
  }
  const Result enough = RunProgram(TestbenchRun(out), largest);
  ASSERT_EQ(enough.code, free_run.code) << enough.output;
  EXPECT_TRUE(Slurp(out / "log.csv") == Slurp(dir / "free" / "log.csv"));
  EXPECT_EQ(Entries(dir), (std::vector<std::string>{"free", "run"}));
}

// A video whose file cannot be written, whether a write fails while the
// frames are encoded (in the encoding thread) or at the index: exit 2, the
// file and the reason named, and neither video.mp4 nor its temporary file
// left; the run folder is as it was.
TEST(TestbenchCli, VideoThatCannotBeWrittenIsReportedAndLeavesNoFile) {
  const fs::path dir = Scratch("video_write");
  const fs::path run = dir / "run";
  ASSERT_LE(RunProgram(TestbenchRun(run)).code, 1);
  const std::vector<std::string> render = {TESTBENCH_BINARY, "render", run.string(), "--width", "640", "--height", "360"};
  const fs::path video = run / "video.mp4";
  const Result free_render = RunProgram(render);
  ASSERT_EQ(free_render.code, 0) << free_render.output;
  const rlim_t size = fs::file_size(video);
  ASSERT_GT(size, 10000u);
  fs::remove(video);
  const std::vector<std::string> before = Entries(run);
  const std::string part = video.string() + ".part.mp4";
  const struct {
    rlim_t limit;
    std::string message;
  } cases[] = {
      {1000, "testbench: video: cannot write " + part + ": File too large"},
      {size - 1, "testbench: video: cannot write the MP4 index to " + part + ": File too large"},
  };
  for (const auto& c : cases) {
    const Result r = RunProgram(render, c.limit);
    EXPECT_EQ(r.code, 2) << "limit " << c.limit << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << "limit " << c.limit << "\n" << r.output;
    EXPECT_EQ(Entries(run), before) << "limit " << c.limit;
  }
}

// A run folder already there is replaced only by a complete one: a run
// that cannot be written leaves the old one as it was.
TEST(TestbenchCli, FailedRunLeavesTheEarlierRunFolderAlone) {
  const fs::path dir = Scratch("keep_old");
  const fs::path out = dir / "run";
  ASSERT_LE(RunProgram(TestbenchRun(out)).code, 1);
  const std::string before = Slurp(out / "log.csv");
  const Result r = RunProgram(TestbenchRun(out), 2000);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(Slurp(out / "log.csv") == before);
  EXPECT_EQ(Entries(dir), std::vector<std::string>{"run"});
}

// In a mount namespace of its own, with a tmpfs mounted on `dir` with
// `options` (flags and data), runs `argv` and reports its exit status,
// output and what it left in `dir`: "code\noutput\n--\nentries". Empty
// when this process may not make the namespace or the mount (not root, or
// no CAP_SYS_ADMIN): the caller skips.
std::string RunOnTmpfs(const fs::path& dir, unsigned long flags, const char* data,
                       const std::vector<std::string>& argv) {
  int fds[2];
  if (pipe(fds) != 0) return "";
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    std::string report;
    if (unshare(CLONE_NEWNS) == 0 && mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) == 0 &&
        mount("tmpfs", dir.c_str(), "tmpfs", flags, data) == 0) {
      const Result r = RunProgram(argv);
      report = std::to_string(r.code) + "\n" + r.output + "\n--\n";
      for (const std::string& e : Entries(dir)) report += e + "\n";
    }
    if (!report.empty() && write(fds[1], report.data(), report.size()) < 0) _exit(1);
    _exit(0);
  }
  close(fds[1]);
  std::string out;
  char buf[4096];
  ssize_t n;
  while ((n = read(fds[0], buf, sizeof buf)) > 0) out.append(buf, static_cast<size_t>(n));
  close(fds[0]);
  waitpid(pid, nullptr, 0);
  return out;
}

TEST(TestbenchCli, FullDiskIsReportedAndLeavesNothing) {
  const fs::path dir = Scratch("full_disk");
  const fs::path out = dir / "run";
  const std::string report = RunOnTmpfs(dir, 0, "size=16k", TestbenchRun(out));
  if (report.empty()) GTEST_SKIP() << "cannot mount a tmpfs here (needs CAP_SYS_ADMIN)";
  EXPECT_EQ(report.substr(0, 2), "2\n") << report;
  EXPECT_NE(report.find(out.string() + ": cannot write the run folder: "), std::string::npos) << report;
  EXPECT_NE(report.find(": No space left on device"), std::string::npos) << report;
  EXPECT_EQ(report.substr(report.find("\n--\n")), "\n--\n") << "left behind: " << report;
}

TEST(TestbenchCli, ReadOnlyFolderIsReportedAndLeavesNothing) {
  const fs::path dir = Scratch("read_only");
  const fs::path out = dir / "run";
  const std::string report = RunOnTmpfs(dir, MS_RDONLY, "size=1m", TestbenchRun(out));
  if (report.empty()) GTEST_SKIP() << "cannot mount a tmpfs here (needs CAP_SYS_ADMIN)";
  EXPECT_EQ(report.substr(0, 2), "2\n") << report;
  EXPECT_NE(report.find(out.string() + ": cannot create the run folder: Read-only file system"), std::string::npos)
      << report;
  EXPECT_EQ(report.substr(report.find("\n--\n")), "\n--\n") << "left behind: " << report;
}

// nmpc-controller opens its frames log before the handshake: a folder it
// cannot write stops it before it sends anything to the board (here no
// board listens: it would wait for answers to HELLO).
TEST(TestbenchCli, ControllerStopsBeforeTheHandshakeWhenItCannotWrite) {
  const fs::path dir = Scratch("controller_unwritable");
  std::ofstream(dir / "file") << "not a folder\n";
  const std::string controller = std::string(NMPC_PROGRAM_DIR) + "/nmpc-controller";
  const auto args = [&](const fs::path& out) {
    return std::vector<std::string>{controller, "--device", "udp://127.0.0.1:9", "--parameters",
                                    "scenarios/params/rig.yaml", "--out", out.string()};
  };
  const fs::path under_file = dir / "file" / "run";
  const Result r = RunProgram(args(under_file));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find(under_file.string() + ": cannot create the run folder: Not a directory"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("HELLO"), std::string::npos) << r.output;

  const fs::path out = dir / "run";
  const Result limited = RunProgram(args(out), 100);  // frames.csv's header is longer
  EXPECT_EQ(limited.code, 2) << limited.output;
  EXPECT_NE(limited.output.find("cannot write (File too large)"), std::string::npos) << limited.output;
  EXPECT_EQ(limited.output.find("HELLO"), std::string::npos) << limited.output;
  EXPECT_EQ(Entries(dir), std::vector<std::string>{"file"});
}

// rig-emulator opens truth.csv and emulator.json (under temporary names)
// before it listens, and gives them their names only once complete.
TEST(TestbenchCli, EmulatorWritesCompleteFilesOrNone) {
  const fs::path dir = Scratch("emulator_unwritable");
  std::ofstream(dir / "file") << "not a folder\n";
  const std::string emulator = std::string(NMPC_PROGRAM_DIR) + "/rig-emulator";
  const auto args = [&](const fs::path& out) {
    return std::vector<std::string>{emulator, "--scenario", "scenarios/tip_disturbance.yaml", "--port", "0",
                                    "--idle-timeout", "0.2", "--rt-priority", "0", "--out", out.string()};
  };
  const fs::path under_file = dir / "file" / "emu";
  const Result r = RunProgram(args(under_file));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find(under_file.string() + ": cannot create the folder: Not a directory"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("listening"), std::string::npos) << r.output;

  // Nobody arms it: exit 1 after the idle timeout, with both files written.
  const Result idle = RunProgram(args(dir / "idle"));
  EXPECT_EQ(idle.code, 1) << idle.output;
  EXPECT_EQ(Entries(dir / "idle"), (std::vector<std::string>{"emulator.json", "truth.csv"}));
  // The same under a limit below truth.csv's header: exit 2, neither file.
  const Result limited = RunProgram(args(dir / "limited"), 100);
  EXPECT_EQ(limited.code, 2) << limited.output;
  EXPECT_NE(limited.output.find("truth.csv: cannot write (File too large)"), std::string::npos) << limited.output;
  EXPECT_TRUE(fs::is_empty(dir / "limited")) << Entries(dir / "limited").front();
}

}  // namespace
