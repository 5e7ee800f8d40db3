// nmpc-controller and rig-emulator as programs, over loopback in real
// time (label hil): the handshake's refusal, SIGTERM's zero command and
// DISARM on the wire, a killed emulator, a flood of garbage during a live
// run, and the board's handling of what its link model duplicates,
// reorders and corrupts and of commands from another port, and
// --keep-cpu-awake's spinner (seen in /proc) through each way a program
// ends. The fake board here is built from docs/protocol.md with the codec
// only; the checks are what goes over the wire and what the programs' own
// logs count.

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "src/udp_socket.hpp"
#include "src/wire_protocol.hpp"

namespace nmpc {
namespace {
namespace fs = std::filesystem;

const std::string kBin = NMPC_PROGRAM_DIR;
const std::string kParams = "scenarios/params/rig.yaml";

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

struct Child {
  pid_t pid = -1;
  fs::path log;
};

Child Start(std::vector<std::string> argv, const fs::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::vector<char*> args;
  for (std::string& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  Child c;
  c.log = log;
  EXPECT_EQ(posix_spawn(&c.pid, args[0], &actions, nullptr, args.data(), environ), 0) << argv[0];
  posix_spawn_file_actions_destroy(&actions);
  return c;
}

// The exit status, or -1 when it did not end within `timeout_s` (killed).
int Wait(const Child& c, double timeout_s) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  int status = 0;
  while (waitpid(c.pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > until) {
      kill(c.pid, SIGKILL);
      waitpid(c.pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The first match of `pattern` (one group) in the child's log, waiting for it.
std::string AwaitInLog(const Child& c, const std::string& pattern, double timeout_s) {
  const std::regex re(pattern);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < until) {
    std::smatch m;
    const std::string text = Slurp(c.log);
    if (std::regex_search(text, m, re)) return m[1];
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return "";
}

fs::path Scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("nmpc-rig-test-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// The CPU lists (Cpus_allowed_list) of the threads of process `pid` that
// run at SCHED_IDLE (policy 5 in /proc/PID/task/TID/stat, field 41).
std::vector<std::string> IdleThreadCpus(pid_t pid) {
  std::vector<std::string> cpus;
  std::error_code ec;
  for (const fs::directory_entry& task : fs::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec)) {
    const std::string stat = Slurp(task.path() / "stat");
    const size_t close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 1));
    std::vector<std::string> f;
    for (std::string x; rest >> x;) f.push_back(x);
    if (f.size() < 39 || f[41 - 3] != "5") continue;
    std::istringstream status(Slurp(task.path() / "status"));
    for (std::string line; std::getline(status, line);) {
      if (line.rfind("Cpus_allowed_list:", 0) == 0) cpus.push_back(line.substr(line.find_first_not_of(" \t", 18)));
    }
  }
  return cpus;
}

// The last CPU this process may use: the one the spinner tests ask for.
int LastAllowedCpu() {
  cpu_set_t set;
  CPU_ZERO(&set);
  sched_getaffinity(0, sizeof set, &set);
  int last = 0;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &set)) last = c;
  }
  return last;
}

// A board made of a socket and the codec: answers HELLO with `info`, and
// once armed sends frames every 25 ms until told to stop.
class FakeBoard {
 public:
  FakeBoard() : socket_({0x7F000001u, 0}) {}
  std::string device() const { return "udp://127.0.0.1:" + std::to_string(socket_.local().port); }
  void Send(const wire::Message& m, Endpoint to) {
    wire::DatagramBuffer b{};
    const std::size_t n = wire::Encode(m, b);
    socket_.SendTo({b.data(), n}, to);
  }
  // Serves until `seconds` have passed or `done` says so; every decoded
  // message it got is kept in order.
  template <class Done>
  void Serve(double seconds, bool send_frames, Done done) {
    const double end = MonotonicSeconds() + seconds;
    double next_frame = MonotonicSeconds();
    while (MonotonicSeconds() < end && !done(received)) {
      socket_.WaitReadable(send_frames && armed ? std::min(end, next_frame) : end);
      {
        wire::DatagramBuffer b{};
        Endpoint from;
        while (const auto n = socket_.ReceiveFrom(b, from)) {
          wire::Message m;
          if (wire::Decode({b.data(), *n}, m) != wire::DecodeStatus::kOk) continue;
          received.push_back(m);
          peer = from;
          if (std::holds_alternative<wire::Hello>(m.payload)) Send({m.seq, info}, from);
          if (std::holds_alternative<wire::Arm>(m.payload)) {
            armed = true;
            next_frame = MonotonicSeconds();
          }
          if (done(received)) return;
        }
      }
      if (send_frames && armed && MonotonicSeconds() >= next_frame) {
        wire::SensorFrame f;
        f.board_time_us = static_cast<std::uint64_t>(seq) * 25000;
        f.status = wire::kStatusArmed;
        f.pendulum_count = 40;  // tilted: the controller commands a nonzero PWM
        Send({seq++, f}, peer);
        next_frame += 0.025;
      }
    }
  }
  wire::BoardInfo info{1, 25000, 100000, 4096, 4096, 10000, 10000, 0};
  std::vector<wire::Message> received;
  Endpoint peer;
  bool armed = false;
  std::uint32_t seq = 0;

 private:
  UdpSocket socket_;
};

// A controller made of a socket and the codec, against rig-emulator:
// HELLO and ARM, repeated until the board answers and reports ARMED (so
// that a link model that corrupts or drops them is ridden out), then a
// COMMAND for every frame, with a PWM of its own for each, kept by the
// COMMAND's seq. A second socket, `other`, may send too.
class FakeController {
 public:
  FakeController() : socket_({0x7F000001u, 0}) {}
  void set_board_port(std::uint16_t port) { board_ = {0x7F000001u, port}; }
  void Send(const wire::Message& m) {
    wire::DatagramBuffer b{};
    const std::size_t n = wire::Encode(m, b);
    socket_.SendTo({b.data(), n}, board_);
  }
  // Runs for `seconds`; each frame's COMMAND (and, when `foreign` is set, a
  // newer COMMAND from `other` with PWM kForeignPwm) goes out at once.
  void Run(double seconds, UdpSocket* foreign = nullptr) {
    const double end = MonotonicSeconds() + seconds;
    double next_try = 0.0;
    while (MonotonicSeconds() < end) {
      if (!armed && MonotonicSeconds() >= next_try) {
        Send({seq_++, have_info ? wire::Payload{wire::Arm{}} : wire::Payload{wire::Hello{wire::kVersion, 25000}}});
        next_try = MonotonicSeconds() + 0.1;
      }
      socket_.WaitReadable(std::min(end, armed ? end : next_try));
      wire::DatagramBuffer b{};
      Endpoint from;
      while (const auto n = socket_.ReceiveFrom(b, from)) {
        wire::Message m;
        if (wire::Decode({b.data(), *n}, m) != wire::DecodeStatus::kOk) continue;
        if (std::holds_alternative<wire::BoardInfo>(m.payload)) have_info = true;
        const auto* f = std::get_if<wire::SensorFrame>(&m.payload);
        if (f == nullptr) continue;
        frames.push_back(*f);
        armed = armed || (f->status & wire::kStatusArmed) != 0;
        if ((f->status & wire::kStatusTripped) != 0) {
          // A stall of this process past the watchdog time: ARM again.
          Send({seq_++, wire::Arm{}});
          ++rearms;
        }
        if ((f->status & wire::kStatusArmed) == 0) continue;
        const std::int32_t pwm = 100 + static_cast<std::int32_t>(commands % 500);
        pwm_by_seq[seq_] = pwm;
        Send({seq_++, wire::SingleCommand(m.seq, pwm)});
        ++commands;
        if (foreign != nullptr) {
          wire::DatagramBuffer fb{};
          const std::size_t k = wire::Encode({seq_ + 1000000u, wire::SingleCommand(m.seq, kForeignPwm)}, fb);
          foreign->SendTo({fb.data(), k}, board_);
          ++foreign_commands;
        }
      }
    }
  }
  // Silence past the watchdog (every held-back datagram delivered), then
  // DISARM, five times over (a link model may corrupt some).
  void Finish() {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    for (int i = 0; i < 5; ++i) {
      Send({seq_++, wire::Disarm{}});
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
    }
  }
  static constexpr std::int32_t kForeignPwm = -7777;
  std::vector<wire::SensorFrame> frames;
  std::map<std::uint32_t, std::int32_t> pwm_by_seq;
  long commands = 0, foreign_commands = 0, rearms = 0;
  bool have_info = false, armed = false;

 private:
  UdpSocket socket_;
  Endpoint board_{0x7F000001u, 0};
  std::uint32_t seq_ = 1;
};

// rig-emulator on tip_disturbance with `sets` (link impairments), driven by
// a FakeController for 1.5 s; returns its emulator.json.
nlohmann::json RunEmulatorAgainst(const std::string& name, const std::vector<std::string>& sets,
                                  FakeController& controller, UdpSocket* foreign = nullptr) {
  const fs::path dir = Scratch(name);
  std::vector<std::string> argv = {kBin + "/rig-emulator", "--scenario", "scenarios/tip_disturbance.yaml", "--port",
                                   "0", "--out", (dir / "emulator").string(), "--duration", "30", "--rt-priority", "0"};
  for (const std::string& s : sets) {
    argv.push_back("--set");
    argv.push_back(s);
  }
  const Child e = Start(argv, dir / "emulator.log");
  const std::string port = AwaitInLog(e, "listening on 127\\.0\\.0\\.1:([0-9]+)", 5.0);
  EXPECT_FALSE(port.empty()) << Slurp(e.log);
  if (port.empty()) return {};
  controller.set_board_port(static_cast<std::uint16_t>(std::stoi(port)));
  controller.Run(1.5, foreign);
  controller.Finish();
  EXPECT_EQ(Wait(e, 10.0), 0) << Slurp(e.log);
  return nlohmann::json::parse(std::ifstream(dir / "emulator" / "emulator.json"));
}

// What the frames say the board applied: the COMMAND in force never goes
// back to an older one, and its PWM is the one that COMMAND carried (a plan
// of one input), or 0 once it has run out (plan index 1).
void ExpectAppliedInOrderAsSent(const FakeController& c) {
  std::uint32_t last = 0;
  long applied_frames = 0;
  for (const wire::SensorFrame& f : c.frames) {
    // Only while armed, and once a command is in force (an ARM clears it).
    if ((f.status & wire::kStatusArmed) == 0 || f.applied_command_seq == 0) continue;
    EXPECT_GE(f.applied_command_seq, last);
    last = std::max(last, f.applied_command_seq);
    const auto it = c.pwm_by_seq.find(f.applied_command_seq);
    ASSERT_NE(it, c.pwm_by_seq.end()) << f.applied_command_seq;
    EXPECT_LE(f.plan_index, 1u);
    EXPECT_EQ(f.pwm_applied, f.plan_index == 0 ? it->second : 0);
    ++applied_frames;
  }
  EXPECT_GT(applied_frames, 20);
}

TEST(RigEmulator, DuplicatedAndReorderedCommandsAreAppliedOnceAndNeverOutOfOrder) {
  FakeController c;
  const nlohmann::json emu = RunEmulatorAgainst(
      "dup-reorder",
      {"link.downlink.duplicate_probability=1", "link.downlink.reorder_probability=0.3",
       "link.downlink.reorder_delay_s=0.06"},
      c);
  ASSERT_FALSE(emu.is_null());
  ExpectAppliedInOrderAsSent(c);
  EXPECT_GT(emu["link"]["held_back"].get<long>(), 0) << emu.dump(2);
  EXPECT_GE(emu["link"]["duplicated"].get<long>(), c.commands);
  // Every command reached the board twice: at most one copy applied, the
  // other a copy of the COMMAND in force (a no-op) or, overtaken, stale.
  EXPECT_LE(emu["board"]["applied"].get<long>(), c.commands + 1 + c.rearms) << emu.dump(2);  // + the ARMs
  EXPECT_GE(emu["board"]["stale"].get<long>() + emu["board"]["copies"].get<long>(), c.commands) << emu.dump(2);
  EXPECT_EQ(emu["board"]["rejected"].get<long>(), 0);
}

TEST(RigEmulator, ACommandTheLinkDropsIsLostInTheTruth) {
  FakeController c;
  const nlohmann::json emu = RunEmulatorAgainst("drop", {"link.downlink.loss_probability=0.3"}, c);
  ASSERT_FALSE(emu.is_null());
  // The independent record: a COMMAND the board applied shows as the
  // command in force in the next frame (no latency, one command a frame).
  std::map<std::uint32_t, bool> seen;
  for (const wire::SensorFrame& f : c.frames) seen[f.applied_command_seq] = true;
  long never_applied = 0;
  for (const auto& [seq, pwm] : c.pwm_by_seq) never_applied += seen.count(seq) == 0;
  // The emulator's truth: the frames whose answer the downlink dropped.
  std::ifstream truth(fs::temp_directory_path() /
                      ("nmpc-rig-test-drop-" + std::to_string(getpid())) / "emulator" / "truth.csv");
  std::string line;
  ASSERT_TRUE(std::getline(truth, line));
  std::vector<std::string> head;
  for (std::stringstream ss(line); std::getline(ss, line, ',');) head.push_back(line);
  const auto column = static_cast<std::size_t>(std::find(head.begin(), head.end(), "command_lost") - head.begin());
  ASSERT_LT(column, head.size());
  long lost = 0;
  while (std::getline(truth, line)) {
    std::vector<std::string> cells;
    for (std::stringstream ss(line); std::getline(ss, line, ',');) cells.push_back(line);
    ASSERT_GT(cells.size(), column);
    lost += cells[column] == "1";
  }
  EXPECT_GT(lost, 10) << emu.dump(2);
  // The last command or two may go out after the last frame recorded.
  EXPECT_NEAR(static_cast<double>(lost), static_cast<double>(never_applied), 2.0) << emu.dump(2);
}

TEST(RigEmulator, CorruptedDatagramsAreRejectedAndCounted) {
  FakeController c;
  const nlohmann::json emu = RunEmulatorAgainst("corrupt", {"link.downlink.corrupt_probability=0.1"}, c);
  ASSERT_FALSE(emu.is_null());
  ExpectAppliedInOrderAsSent(c);
  EXPECT_GT(emu["link"]["corrupted"].get<long>(), 0) << emu.dump(2);
  // Each datagram with a flipped bit, and only those, rejected.
  EXPECT_EQ(emu["board"]["rejected"].get<long>(), emu["link"]["corrupted"].get<long>()) << emu.dump(2);
  EXPECT_GT(emu["board"]["applied"].get<long>(), 20);
}

TEST(RigEmulator, CommandsFromAnotherSourcePortAreIgnored) {
  FakeController c;
  UdpSocket other({0x7F000001u, 0});
  const nlohmann::json emu = RunEmulatorAgainst("foreign", {}, c, &other);
  ASSERT_FALSE(emu.is_null());
  ExpectAppliedInOrderAsSent(c);  // every PWM in force is the peer's
  for (const wire::SensorFrame& f : c.frames) EXPECT_NE(f.pwm_applied, FakeController::kForeignPwm);
  EXPECT_GT(c.foreign_commands, 20);
  EXPECT_EQ(emu["board"]["wrong_source"].get<long>(), c.foreign_commands) << emu.dump(2);
}

TEST(RigPrograms, TheControllerRefusesABoardWhoseEncoderDisagrees) {
  const fs::path dir = Scratch("refused");
  FakeBoard board;
  board.info.cart_counts_per_rev = 2048;
  const Child c = Start({kBin + "/nmpc-controller", "--device", board.device(), "--parameters", kParams, "--out",
                         (dir / "run").string(), "--rt-priority", "0"},
                        dir / "controller.log");
  board.Serve(3.0, false, [](const auto& got) { return !got.empty() && got.size() >= 1; });
  board.Serve(0.5, false, [](const auto&) { return false; });
  EXPECT_EQ(Wait(c, 5.0), 4);
  const std::string log = Slurp(c.log);
  EXPECT_NE(log.find("2048"), std::string::npos) << log;
  EXPECT_NE(log.find("4096"), std::string::npos) << log;
  for (const wire::Message& m : board.received) EXPECT_FALSE(std::holds_alternative<wire::Arm>(m.payload));
  EXPECT_FALSE(fs::exists(dir / "run"));
}

TEST(RigPrograms, SigtermSendsAZeroCommandThenDisarmAndExitsZero) {
  const fs::path dir = Scratch("sigterm");
  FakeBoard board;
  const Child c = Start({kBin + "/nmpc-controller", "--device", board.device(), "--parameters", kParams, "--out",
                         (dir / "run").string(), "--no-figures", "--rt-priority", "0"},
                        dir / "controller.log");
  // Twenty frames, then SIGTERM, then listen until DISARM arrives.
  board.Serve(5.0, true, [&](const auto&) { return board.seq >= 20; });
  ASSERT_GE(board.seq, 20u) << Slurp(c.log);
  kill(c.pid, SIGTERM);
  board.Serve(2.0, true, [](const auto& got) {
    return !got.empty() && std::holds_alternative<wire::Disarm>(got.back().payload);
  });
  EXPECT_EQ(Wait(c, 10.0), 0) << Slurp(c.log);
  ASSERT_GE(board.received.size(), 3u);
  const wire::Message& last = board.received.back();
  const wire::Message& zero = board.received[board.received.size() - 2];
  ASSERT_TRUE(std::holds_alternative<wire::Disarm>(last.payload));
  ASSERT_TRUE(std::holds_alternative<wire::Command>(zero.payload));
  EXPECT_EQ(std::get<wire::Command>(zero.payload).pwm, wire::Command{}.pwm);
  EXPECT_GT(last.seq, zero.seq);
  // Before the signal the commands were not zero: the zero is the stop's.
  bool nonzero = false;
  for (size_t i = 0; i + 2 < board.received.size(); ++i) {
    if (const auto* cmd = std::get_if<wire::Command>(&board.received[i].payload)) nonzero = nonzero || cmd->pwm[0] != 0;
  }
  EXPECT_TRUE(nonzero);
  EXPECT_TRUE(fs::exists(dir / "run" / "summary.json"));
  EXPECT_TRUE(fs::exists(dir / "run" / "frames.csv"));
}

TEST(RigPrograms, AKilledEmulatorEndsTheControllerClearlyWithCompleteLogs) {
  const fs::path dir = Scratch("killed");
  const Child e = Start({kBin + "/rig-emulator", "--scenario", "scenarios/tip_disturbance.yaml", "--port", "0",
                         "--out", (dir / "emulator").string(), "--duration", "30", "--rt-priority", "0"},
                        dir / "emulator.log");
  const std::string port = AwaitInLog(e, "listening on 127\\.0\\.0\\.1:([0-9]+)", 5.0);
  ASSERT_FALSE(port.empty()) << Slurp(e.log);
  const Child c = Start({kBin + "/nmpc-controller", "--device", "udp://127.0.0.1:" + port, "--parameters", kParams,
                         "--config", "scenarios/tip_disturbance.yaml", "--out", (dir / "run").string(),
                         "--no-figures", "--silence-timeout", "0.3", "--rt-priority", "0"},
                        dir / "controller.log");
  ASSERT_FALSE(AwaitInLog(c, "(ARM sent)", 5.0).empty()) << Slurp(c.log);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  kill(e.pid, SIGKILL);
  Wait(e, 2.0);
  EXPECT_EQ(Wait(c, 5.0), 5);
  const std::string log = Slurp(c.log);
  EXPECT_NE(log.find("the board went silent"), std::string::npos) << log;
  const nlohmann::json s = nlohmann::json::parse(std::ifstream(dir / "run" / "summary.json"));
  EXPECT_EQ(s["end"], "board_silent");
  // About a second of frames, each in frames.csv and in log.csv.
  const long frames = s["loop_counters"]["frames"].get<long>();
  EXPECT_GT(frames, 20);
  const std::string csv = Slurp(dir / "run" / "frames.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), frames + 1);
  EXPECT_TRUE(fs::exists(dir / "run" / "log.csv"));
}

TEST(RigPrograms, AGarbageFloodIsNeverAcceptedAndCausesNoMisses) {
  const fs::path dir = Scratch("flood");
  const Child e = Start({kBin + "/rig-emulator", "--scenario", "scenarios/tip_disturbance.yaml", "--port", "0",
                         "--out", (dir / "emulator").string(), "--duration", "3", "--rt-priority", "0"},
                        dir / "emulator.log");
  const std::string port = AwaitInLog(e, "listening on 127\\.0\\.0\\.1:([0-9]+)", 5.0);
  ASSERT_FALSE(port.empty()) << Slurp(e.log);
  const Child c = Start({kBin + "/nmpc-controller", "--device", "udp://127.0.0.1:" + port, "--parameters", kParams,
                         "--config", "scenarios/tip_disturbance.yaml", "--duration", "3", "--out",
                         (dir / "run").string(), "--no-figures", "--rt-priority", "0"},
                        dir / "controller.log");
  const std::string controller_port = AwaitInLog(c, "from [0-9.]+:([0-9]+)", 5.0);
  ASSERT_FALSE(controller_port.empty()) << Slurp(c.log);
  ASSERT_FALSE(AwaitInLog(c, "(ARM sent)", 5.0).empty()) << Slurp(c.log);

  // 2 s of garbage, 1000 datagrams each way, from another port: random
  // bytes, commands with a broken CRC, and well-formed COMMANDs and frames
  // (ignored: not from the peer or the board).
  UdpSocket flood({0x7F000001u, 0});
  const Endpoint board{0x7F000001u, static_cast<std::uint16_t>(std::stoi(port))};
  const Endpoint controller{0x7F000001u, static_cast<std::uint16_t>(std::stoi(controller_port))};
  std::mt19937 rng(5);
  int sent = 0;
  const double start = MonotonicSeconds();
  for (int i = 0; i < 1000; ++i) {
    wire::DatagramBuffer b{};
    std::size_t n = 0;
    switch (i % 3) {
      case 0:
        n = rng() % b.size();
        for (std::size_t j = 0; j < n; ++j) b[j] = static_cast<std::uint8_t>(rng());
        break;
      case 1:
        n = wire::Encode({1000000u + static_cast<std::uint32_t>(i), wire::SingleCommand(0, 10000)}, b);
        b[n - 1] ^= 0x01;  // the CRC
        break;
      default:
        n = wire::Encode({1000000u + static_cast<std::uint32_t>(i), wire::SingleCommand(0, 10000)}, b);
        break;
    }
    flood.SendTo({b.data(), n}, board);
    wire::SensorFrame f;
    f.status = wire::kStatusArmed;
    f.pendulum_count = 1000;
    const std::size_t m = wire::Encode({1000000u + static_cast<std::uint32_t>(i), f}, b);
    flood.SendTo({b.data(), m}, controller);
    sent += 2;
    while (MonotonicSeconds() < start + 0.002 * (i + 1)) std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  EXPECT_EQ(Wait(c, 15.0), 0) << Slurp(c.log);
  EXPECT_EQ(Wait(e, 10.0), 0) << Slurp(e.log);
  const nlohmann::json s = nlohmann::json::parse(std::ifstream(dir / "run" / "summary.json"));
  const nlohmann::json emu = nlohmann::json::parse(std::ifstream(dir / "emulator" / "emulator.json"));
  // The controller: every flood frame dropped as from another address, none
  // controlled on; every command it sent (and its ARM) the only ones applied.
  EXPECT_EQ(s["link_counters"]["wrong_source"].get<long>(), 1000);
  EXPECT_EQ(s["link_counters"]["accepted"].get<long>(),
            s["loop_counters"]["frames"].get<long>() + s["loop_counters"]["stale_frames"].get<long>() +
                s["loop_counters"]["frames_before_start"].get<long>() + s["link_counters"]["frames_skipped"].get<long>() +
                2)  // the BOARD_INFO, and the frame whose board time ended the run
      << s.dump(2);
  // The board: all 1000 flood datagrams rejected (not decoded) or ignored
  // (from another address), none applied beyond the controller's own commands.
  EXPECT_EQ(emu["board"]["applied"].get<long>(), s["loop_counters"]["commands"].get<long>() + 1) << emu.dump(2);
  EXPECT_GE(emu["board"]["rejected"].get<long>() + emu["board"]["wrong_source"].get<long>(), 1000);
  EXPECT_EQ(s["deadline_monitor"]["misses"].get<long>(), 0) << s["deadline_monitor"].dump();
  EXPECT_EQ(emu["board"]["watchdog_trips"].get<long>(), 0);
}

TEST(RigPrograms, KeepCpuAwakeSpinsOnTheControlCpuUntilSigterm) {
  const fs::path dir = Scratch("awake-sigterm");
  const std::string cpu = std::to_string(LastAllowedCpu());
  FakeBoard board;
  const Child c = Start({kBin + "/nmpc-controller", "--device", board.device(), "--parameters", kParams, "--out",
                         (dir / "run").string(), "--no-figures", "--rt-priority", "0", "--cpu", cpu,
                         "--keep-cpu-awake"},
                        dir / "controller.log");
  board.Serve(5.0, true, [&](const auto&) { return board.seq >= 20; });
  ASSERT_GE(board.seq, 20u) << Slurp(c.log);
  EXPECT_EQ(IdleThreadCpus(c.pid), std::vector<std::string>{cpu}) << Slurp(c.log);
  kill(c.pid, SIGTERM);
  board.Serve(2.0, true, [](const auto& got) {
    return !got.empty() && std::holds_alternative<wire::Disarm>(got.back().payload);
  });
  EXPECT_EQ(Wait(c, 10.0), 0) << Slurp(c.log);
  const std::string log = Slurp(c.log);
  EXPECT_NE(log.find("keeping CPU " + cpu + " awake"), std::string::npos) << log;
  EXPECT_EQ(log.find("the spinner that keeps"), std::string::npos) << log;  // no fallback
  ASSERT_FALSE(board.received.empty());
  EXPECT_TRUE(std::holds_alternative<wire::Disarm>(board.received.back().payload));
  EXPECT_TRUE(fs::exists(dir / "run" / "summary.json"));
}

TEST(RigPrograms, KeepCpuAwakeEndsWithASilentBoardARefusalAndNeedsACpu) {
  const fs::path dir = Scratch("awake-ends");
  const std::string cpu = std::to_string(LastAllowedCpu());
  {
    // Twenty frames, then silence: exit 5 with complete logs.
    FakeBoard board;
    const Child c = Start({kBin + "/nmpc-controller", "--device", board.device(), "--parameters", kParams, "--out",
                           (dir / "silent").string(), "--no-figures", "--rt-priority", "0", "--silence-timeout",
                           "0.3", "--cpu", cpu, "--keep-cpu-awake"},
                          dir / "silent.log");
    board.Serve(5.0, true, [&](const auto&) { return board.seq >= 20; });
    EXPECT_EQ(IdleThreadCpus(c.pid), std::vector<std::string>{cpu}) << Slurp(c.log);
    board.Serve(1.0, false, [](const auto&) { return false; });
    EXPECT_EQ(Wait(c, 5.0), 5) << Slurp(c.log);
    EXPECT_TRUE(fs::exists(dir / "silent" / "summary.json"));
  }
  {
    // The refused handshake: exit 4.
    FakeBoard board;
    board.info.cart_counts_per_rev = 2048;
    const Child c = Start({kBin + "/nmpc-controller", "--device", board.device(), "--parameters", kParams, "--out",
                           (dir / "refused").string(), "--rt-priority", "0", "--cpu", cpu, "--keep-cpu-awake"},
                          dir / "refused.log");
    board.Serve(3.0, false, [](const auto& got) { return !got.empty(); });
    board.Serve(0.5, false, [](const auto&) { return false; });
    EXPECT_EQ(Wait(c, 5.0), 4) << Slurp(c.log);
  }
  {
    // Without --cpu there is no CPU to keep awake: bad input.
    const Child c = Start({kBin + "/nmpc-controller", "--device", "udp://127.0.0.1:9", "--parameters", kParams,
                           "--keep-cpu-awake"},
                          dir / "no-cpu.log");
    EXPECT_EQ(Wait(c, 5.0), 2);
    EXPECT_NE(Slurp(c.log).find("--cpu"), std::string::npos) << Slurp(c.log);
  }
  {
    // The emulator: its spinner while it waits for an ARM, and SIGTERM ends it (exit 0).
    const Child e = Start({kBin + "/rig-emulator", "--scenario", "scenarios/tip_disturbance.yaml", "--port", "0",
                           "--out", (dir / "emulator").string(), "--rt-priority", "0", "--cpu", cpu,
                           "--keep-cpu-awake"},
                          dir / "emulator.log");
    ASSERT_FALSE(AwaitInLog(e, "listening on 127\\.0\\.0\\.1:([0-9]+)", 5.0).empty()) << Slurp(e.log);
    EXPECT_EQ(IdleThreadCpus(e.pid), std::vector<std::string>{cpu}) << Slurp(e.log);
    kill(e.pid, SIGTERM);
    EXPECT_EQ(Wait(e, 5.0), 0) << Slurp(e.log);
    const std::string log = Slurp(e.log);
    EXPECT_NE(log.find("keeping CPU " + cpu + " awake"), std::string::npos) << log;
    EXPECT_NE(log.find("stop_requested"), std::string::npos) << log;
  }
}

// link.keep_cpus_awake: testbench's UDP transport starts both programs
// with --keep-cpu-awake on the CPUs it pins them to (their own logs say so).
TEST(RigPrograms, TestbenchPassesKeepCpusAwakeToBothPrograms) {
  if (std::thread::hardware_concurrency() < 2) GTEST_SKIP() << "one CPU: the programs are not pinned";
  const fs::path dir = Scratch("awake-testbench");
  const Child t = Start({kBin + "/testbench", "run", "scenarios/tip_disturbance.yaml", "--set", "link.transport=udp",
                         "--set", "link.keep_cpus_awake=true", "--set", "duration_s=2", "--no-figures", "--out",
                         (dir / "run").string()},
                        dir / "testbench.log");
  const int status = Wait(t, 60.0);
  EXPECT_TRUE(status == 0 || status == 1) << status << Slurp(t.log);  // 1: a 2 s run may miss its expectations
  const std::string controller = Slurp(dir / "run" / "controller" / "stderr.log");
  const std::string emulator = Slurp(dir / "run" / "emulator" / "stderr.log");
  EXPECT_NE(controller.find("keeping CPU 1 awake"), std::string::npos) << controller;
  EXPECT_NE(emulator.find("keeping CPU 0 awake"), std::string::npos) << emulator;
}

}  // namespace
}  // namespace nmpc
