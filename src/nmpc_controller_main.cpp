// nmpc-controller: the NMPC as a real-time program that talks to a board
// over UDP (docs/protocol.md): a real board or rig-emulator.
//   nmpc-controller --device udp://HOST:PORT --parameters FILE [--config FILE]
//                   [--duration S] [--out RUN_DIR] [--rt-priority N] [--cpu K [--keep-cpu-awake]]
//                   [--no-arm] [--step-deadline S]
// Exit status: 0 the run ended (duration, SIGINT or SIGTERM, or the board
// fell silent after the plausibility check stopped the motor), 2 bad input,
// 3 internal error, 4 the handshake refused to arm (or no board answered),
// 5 the board went silent during the run, 3 also when the socket cannot be
// waited on (after a zero command and DISARM, with complete logs).

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/chrono.h>
#include <fmt/format.h>

#include "plant/input_error.hpp"
#include "plant/lumped_constants.hpp"
#include "src/controller_loop.hpp"
#include "src/cpu_keep_awake.hpp"
#include "src/exit_status.hpp"
#include "src/frame_ring.hpp"
#include "src/output_file.hpp"
#include "src/realtime.hpp"
#include "src/rig_records.hpp"
#include "src/run_scenario.hpp"
#include "src/scenario.hpp"
#include "src/udp_link.hpp"

namespace {

constexpr int kExitRefused = 4;
constexpr int kExitBoardSilent = 5;

std::atomic<bool> g_stop{false};

extern "C" void OnStopSignal(int) { g_stop.store(true, std::memory_order_relaxed); }

void InstallStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: the wait in ppoll returns EINTR
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

struct Args {
  std::string device, parameters, config, out;
  double duration_s = 0.0;
  int rt_priority = 80;
  int cpu = -1;
  bool keep_cpu_awake = false;
  bool no_arm = false;
  bool no_figures = false;
  double silence_s = 0.5;
  std::size_t ring = 8192;
  std::optional<double> step_deadline_s;  // --step-deadline; none: StepDeadlineOf's default
  std::optional<int> command_copies;          // --command-copies; none: the configuration's
  std::optional<double> command_copy_spacing_s;  // --command-copy-spacing; none: the configuration's
};

// The step's deadline on the rig (docs/controller.md, "The step's
// deadline"): --step-deadline when given, else the configuration's
// controller.step_deadline_s when it sets one, else kRigStepDeadlineS.
// 10 ms is 40 % of the 25 ms sample: it leaves 15 ms for the frame's and
// the command's way over the link and the scheduler's wake-up, so that a
// step cut off at its deadline still answers before the next frame, and
// it lies far above any step of the shipped configuration (a few ms), so
// that it cuts off only a step whose caps run out of bounds.
constexpr double kRigStepDeadlineS = 0.010;
double StepDeadlineOf(const Args& a, const nmpc::NmpcConfig& config) {
  if (a.step_deadline_s) return *a.step_deadline_s;
  return config.step_deadline_s > 0.0 ? config.step_deadline_s : kRigStepDeadlineS;
}

// Drains the ring into frames.csv and memory until told to stop, then once
// more: the real-time thread never waits for it. When frames.csv cannot be
// written (a full disk), the writer says so once, keeps the records in
// memory and writes no more; the run goes on and error() has the reason.
class Writer {
 public:
  Writer(nmpc::FrameRing& ring, nmpc::OutputFile& csv, std::size_t horizon_points)
      : ring_(ring), csv_(csv), scratch_() {
    scratch_.predicted_p.assign(horizon_points, 0.0);
    scratch_.predicted_theta.assign(horizon_points, 0.0);
  }
  void Run() {
    while (!done_.load(std::memory_order_acquire)) {
      DrainOnce();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    DrainOnce();
  }
  void Finish() { done_.store(true, std::memory_order_release); }
  // Set when frames.csv could not be written; read after the thread ends.
  const std::optional<nmpc::WriteError>& error() const { return error_; }
  std::vector<nmpc::FrameRecord> records;
  std::uint32_t first_tripped_seq = 0;
  bool saw_trip = false;

 private:
  void DrainOnce() {
    while (ring_.Pop(scratch_)) {
      Append([&] { nmpc::WriteFramesCsvRow(csv_, scratch_); });
      if (!saw_trip && (scratch_.status & nmpc::wire::kStatusTripped) != 0) {
        saw_trip = true;
        first_tripped_seq = scratch_.seq;
        fmt::print(stderr, "nmpc-controller: warning: the board reports its watchdog TRIPPED at frame {}\n",
                   scratch_.seq);
      }
      records.push_back(scratch_);
    }
    Append([&] { csv_.Flush(); });
  }
  template <typename F>
  void Append(F&& write) {
    if (error_) return;
    try {
      write();
    } catch (const nmpc::WriteError& e) {
      error_ = e;
      fmt::print(stderr, "nmpc-controller: error: {}; the run goes on, its run folder will not be written\n",
                 e.what());
    }
  }
  nmpc::FrameRing& ring_;
  nmpc::OutputFile& csv_;
  nmpc::FrameRecord scratch_;
  std::atomic<bool> done_{false};
  std::optional<nmpc::WriteError> error_;
};

int RunController(const Args& a) {
  nmpc::Scenario sc = nmpc::LoadControllerConfig(a.config, a.parameters);
  sc.controller.step_deadline_s = StepDeadlineOf(a, sc.controller);
  if (!(sc.controller.step_deadline_s < sc.controller.sample_s)) {
    throw nmpc::InputError({"--step-deadline", 0, 0},
                           fmt::format("{} s is not below the sample period {} s", sc.controller.step_deadline_s,
                                       sc.controller.sample_s));
  }
  if (a.command_copies) sc.controller.command_copies = *a.command_copies;
  if (a.command_copy_spacing_s) sc.controller.command_copy_spacing_s = *a.command_copy_spacing_s;
  if (!(sc.controller.command_copy_spacing_s < sc.controller.sample_s)) {
    throw nmpc::InputError({"--command-copy-spacing", 0, 0},
                           fmt::format("{} s is not below the sample period {} s", sc.controller.command_copy_spacing_s,
                                       sc.controller.sample_s));
  }
  nmpc::Endpoint board;
  try {
    board = nmpc::ParseUdpDevice(a.device);
  } catch (const std::invalid_argument& e) {
    throw nmpc::InputError({"--device", 0, 0}, e.what());
  }
  const double sample_s = sc.controller.sample_s;
  const std::string out =
      a.out.empty() ? (std::filesystem::path("runs") /
                       fmt::format("rig-{:%Y%m%d-%H%M%S}", fmt::localtime(std::time(nullptr))))
                          .string()
                    : a.out;

  nmpc::NmpcController controller(nmpc::DeriveLumpedConstants(sc.parameters), sc.controller);
  nmpc::ControllerLoopOptions lo;
  lo.decoders = {nmpc::QuadratureEncoder(sc.parameters.encoders.cart_counts_per_rev,
                                         sc.parameters.drive.pulley_radius_m),
                 nmpc::QuadratureEncoder(sc.parameters.encoders.pendulum_counts_per_rev)};
  lo.decoders.cart.Reset(sc.initial_state[nmpc::kP]);
  lo.decoders.pendulum.Reset(sc.initial_state[nmpc::kTheta]);
  lo.sample_period_us = static_cast<std::uint32_t>(std::llround(sample_s * 1e6));
  lo.duration_s = a.duration_s > 0.0 ? a.duration_s : std::numeric_limits<double>::infinity();
  lo.silence_timeout_s = a.silence_s;
  lo.rearm_after_frames = sc.rearm_after_frames;
  lo.start_when_armed = !a.no_arm;
  lo.events = sc.events;
  lo.plausibility = sc.plausibility;
  lo.excitation = sc.excitation;

  InstallStopHandlers();
  nmpc::UdpDeviceLink link(board, {0, 0}, &g_stop);
  const std::size_t points = static_cast<std::size_t>(sc.controller.horizon) + 1;
  nmpc::FrameRing ring(a.ring, points);

  // frames.csv grows as the run goes beside the run folder, as
  // .RUN.frames.csv.part until the run ends, then RUN.frames.csv until the
  // run folder holds it. Opened before the handshake, so that a folder that
  // cannot be written stops the program before it arms the board.
  const std::filesystem::path parent = std::filesystem::path(out).has_parent_path()
                                           ? std::filesystem::path(out).parent_path()
                                           : std::filesystem::path(".");
  try {
    std::filesystem::create_directories(parent);
  } catch (const std::filesystem::filesystem_error& e) {
    throw nmpc::InputError({out, 0, 0}, "cannot create the run folder: " + e.code().message());
  }
  nmpc::StagedFile frames_file(out + ".frames.csv");
  nmpc::OutputFile& csv = frames_file.file();
  nmpc::WriteFramesCsvHeader(csv);
  csv.Flush();

  // The writer starts before the real-time settings, so that it keeps the
  // normal policy, and with the stop signals blocked, so that they reach
  // the real-time thread's wait.
  Writer writer(ring, csv, points);
  if (std::isfinite(lo.duration_s)) {
    // Room for every frame of the run and of the handshake and stop, so
    // that the writer's vector does not grow (and reallocate) mid-run.
    writer.records.reserve(static_cast<std::size_t>(lo.duration_s / sample_s) + 1024);
  }
  sigset_t block, old;
  sigemptyset(&block);
  sigaddset(&block, SIGINT);
  sigaddset(&block, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &block, &old);
  // Off the control thread's CPU, so that its file writes and allocations
  // never hold that CPU in the kernel when a frame arrives.
  std::thread writer_thread([&] {
    const std::string w = nmpc::AvoidCpu(a.cpu);
    if (!w.empty()) fmt::print(stderr, "nmpc-controller: warning: the log writer: {}\n", w);
    writer.Run();
  });
  pthread_sigmask(SIG_SETMASK, &old, nullptr);

  for (const std::string& w : {nmpc::LockAndPrefaultMemory(), nmpc::UseFifoScheduling(a.rt_priority),
                               nmpc::PinToCpu(a.cpu)}) {
    if (!w.empty()) fmt::print(stderr, "nmpc-controller: warning: {}\n", w);
  }
  // Until the loop has stopped: a halted CPU would wake late for each frame.
  nmpc::CpuKeepAwake awake(a.keep_cpu_awake ? a.cpu : -1);
  if (!awake.warning().empty()) {
    fmt::print(stderr, "nmpc-controller: warning: {}\n", awake.warning());
  } else if (awake.running()) {
    fmt::print(stderr, "nmpc-controller: keeping CPU {} awake (a SCHED_IDLE spinner)\n", a.cpu);
  }

  nmpc::ControllerLoop loop(controller, link, lo);
  const auto finish_writer = [&] {
    writer.Finish();
    writer_thread.join();
  };
  fmt::print(stderr, "nmpc-controller: HELLO to {} from {} (protocol {}, {} us)\n", nmpc::ToString(board),
             nmpc::ToString(link.local()), nmpc::wire::kVersion, lo.sample_period_us);
  if (sc.controller.step_deadline_s > 0.0) {
    fmt::print(stderr, "nmpc-controller: step deadline {:.3g} ms (--step-deadline)\n",
               sc.controller.step_deadline_s * 1e3);
  } else {
    fmt::print(stderr, "nmpc-controller: no step deadline (--step-deadline 0): a step ends at its caps only\n");
  }
  try {
    const nmpc::wire::BoardInfo& info = loop.Connect();
    fmt::print(stderr,
               "nmpc-controller: board firmware {:#010x}: {} us, watchdog {} us, encoders {}/{} counts per rev, "
               "PWM full scale {} (limit {})\n",
               info.firmware_id, info.sample_period_us, info.watchdog_us, info.cart_counts_per_rev,
               info.pendulum_counts_per_rev, info.pwm_full_scale, info.pwm_limit);
  } catch (const nmpc::HandshakeError& e) {
    finish_writer();  // frames_file, uncommitted, is removed
    fmt::print(stderr, "nmpc-controller: {} (board {}, parameter file {})\n", e.what(), nmpc::ToString(board),
               sc.parameters_file);
    return kExitRefused;
  }
  if (!a.no_arm) {
    loop.Arm();
    fmt::print(stderr, "nmpc-controller: ARM sent; controlling\n");
  } else {
    fmt::print(stderr, "nmpc-controller: --no-arm: watching frames, the motor stays off\n");
  }
  const nmpc::LoopEnd end = loop.Run(ring, &g_stop);
  loop.Stop();  // a zero command, then DISARM
  awake.Stop();
  if (const nmpc::LoopStop& stop = loop.stop(); stop.verdict.reason != nmpc::StopReason::kNone) {
    fmt::print(stderr,
               "nmpc-controller: warning: stopped the motor at t = {:.3f} s (frame {}): implausible measurement, "
               "{} {:.6g} beyond the bound {:.6g} (plausibility); zero command and DISARM sent\n",
               stop.t_s, stop.seq, nmpc::ToString(stop.verdict.reason), stop.verdict.value, stop.verdict.bound);
  }
  finish_writer();
  if (writer.error()) throw *writer.error();
  frames_file.Commit();

  // The run folder: the controller's view only (no plant here).
  std::vector<nmpc::FrameRecord>& frames = writer.records;
  const std::uint32_t full_scale = loop.board_info().pwm_full_scale;
  const std::vector<nmpc::TruthRecord> rows = nmpc::TruthFromFrames(frames, sample_s, full_scale);
  const std::vector<nmpc::LoopSample> log = nmpc::MergeRecords(rows, frames, sc.events);
  const nmpc::DeadlineStats deadline = nmpc::ComputeDeadlineStats(frames, sample_s);
  const nmpc::ControllerLoopCounters& c = loop.counters();
  const nmpc::UdpLinkCounters& l = link.counters();
  const nmpc::wire::BoardInfo& info = loop.board_info();
  nlohmann::json extra = {
      {"transport", "udp"},
      {"device", a.device},
      {"end", nmpc::ToString(end)},
      {"board_info",
       {{"firmware_id", info.firmware_id}, {"sample_period_us", info.sample_period_us},
        {"watchdog_us", info.watchdog_us}, {"cart_counts_per_rev", info.cart_counts_per_rev},
        {"pendulum_counts_per_rev", info.pendulum_counts_per_rev}, {"pwm_full_scale", info.pwm_full_scale},
        {"pwm_limit", info.pwm_limit}, {"cart_travel_counts", info.cart_travel_counts}}},
      {"deadline_monitor", deadline.ToJson(sample_s)},
      {"loop_counters",
       {{"frames", c.frames}, {"frames_missed", c.frames_missed}, {"stale_frames", c.stale_frames},
        {"frames_before_start", c.frames_before_start}, {"commands", c.commands}, {"command_copies", c.command_copies}, {"rearms", c.rearms},
        {"tripped_frames", c.tripped_frames}, {"non_finite_measurements", c.non_finite_measurements},
        {"stopped_frames", c.stopped_frames}}},
      {"link_counters",
       {{"datagrams", l.datagrams}, {"accepted", l.accepted}, {"wrong_source", l.wrong_source},
        {"rejected", l.rejected_total()}, {"frames_skipped", l.frames_skipped}, {"send_failures", l.send_failures},
        {"wait_error", l.wait_error}}},
      {"ring", {{"capacity", ring.capacity()}, {"dropped", ring.dropped()}}},
      {"controller_counters",
       {{"fallbacks_to_shifted_plan", controller.counters().fallbacks_to_shifted_plan},
        {"fallbacks_to_zero", controller.counters().fallbacks_to_zero},
        {"qp_failures", controller.counters().qp_failures},
        {"non_finite", controller.counters().non_finite},
        {"step_deadline_stops", controller.counters().deadline_stops},
        {"step_deadline_hits", controller.counters().deadline_hits}}},
      {"step_deadline_s", sc.controller.step_deadline_s}};
  if (!frames.empty()) {
    // The board's own totals, as its last frame reported them.
    extra["board_counters"] = {{"commands_ignored", frames.back().board_commands_ignored},
                               {"packets_rejected", frames.back().board_packets_rejected}};
  }
  nmpc::RunExtras extras;
  extras.figures = !a.no_figures;
  extras.rig_log = true;
  // The run folder takes frames.csv as a second name (no copy on a full
  // disk); the file beside it goes only once the folder is complete, and
  // stays, complete, when the folder cannot be written.
  nmpc::RunOutcome r;
  try {
    r = nmpc::WriteRunFolder(sc, log, extra, out, extras, [&](const std::string& dir) {
      std::filesystem::create_hard_link(frames_file.path(), std::filesystem::path(dir) / "frames.csv");
      nmpc::WriteDeadlineCsv((std::filesystem::path(dir) / "deadline.csv").string(), frames, sample_s);
    });
  } catch (const nmpc::InputError&) {
    fmt::print(stderr, "nmpc-controller: the frames as they came are in {}\n", frames_file.path());
    throw;
  }
  std::filesystem::remove(frames_file.path());
  fmt::print(stderr, "nmpc-controller: {} frames, {} commands, {} deadline misses, {} records dropped -> {}\n",
             c.frames, c.commands, deadline.late_commands + deadline.slow_commands, ring.dropped(), r.out_dir);
  if (end == nmpc::LoopEnd::kLinkClosed) {
    fmt::print(stderr, "nmpc-controller: cannot wait on the UDP socket ({}); zero command and DISARM sent, logs complete\n",
               std::strerror(l.wait_error));
    return nmpc::kExitInternalError;
  }
  if (end == nmpc::LoopEnd::kBoardSilent) {
    fmt::print(stderr,
               "nmpc-controller: the board went silent: no frame for {} s (the last was seq {}); zero command and "
               "DISARM sent, logs complete\n",
               a.silence_s, frames.empty() ? 0u : frames.back().seq);
    return kExitBoardSilent;
  }
  return nmpc::kExitPass;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "nmpc-controller: the NMPC against a board over UDP (docs/protocol.md): the rig's board or rig-emulator.\n"
      "HELLO, check BOARD_INFO against the parameter file, ARM, then one COMMAND for every SENSOR_FRAME;\n"
      "SIGINT or SIGTERM: a zero COMMAND, DISARM, logs flushed, exit 0.\n"
      "Exit status: 0 the run ended (also by the board falling silent after the plausibility stop),\n"
      "2 bad input, 3 internal error, 4 refused to arm (mismatch, or no board answered), 5 the board\n"
      "went silent during the run otherwise (logs complete); 3 also when the socket\n"
      "cannot be waited on (after a zero COMMAND and DISARM, logs complete)."};
  Args a;
  app.add_option("--device", a.device, "The board, udp://HOST:PORT")->required();
  app.add_option("--parameters", a.parameters, "Parameter file (docs/parameters.md): the model, the encoders")
      ->required();
  app.add_option("--config", a.config,
                 "Scenario-format file: its controller, timing, link.rearm_after_frames, plausibility, initial_state "
                 "(the pose at count 0), excitation (an identification experiment's open-loop input), set_point and "
                 "measurement_nan events are used");
  app.add_option("--duration", a.duration_s, "Seconds of board time from the first armed frame (default: until a signal)")
      ->check(CLI::PositiveNumber);
  app.add_option("--out", a.out, "Run folder to write (default runs/rig-DATE-TIME)");
  app.add_option("--rt-priority", a.rt_priority, "SCHED_FIFO priority of the control thread, 0 for none")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  CLI::Option* cpu =
      app.add_option("--cpu", a.cpu, "CPU to pin the control thread to (default: none)")->check(CLI::NonNegativeNumber);
  app.add_flag("--keep-cpu-awake", a.keep_cpu_awake,
               "Keep the --cpu CPU from idling until the run ends: a spinner thread on it at SCHED_IDLE, which any "
               "other thread preempts. For VMs whose idle CPUs halt and wake late (README, 'Running on the rig'); "
               "costs that CPU at 100 %")
      ->needs(cpu);
  app.add_option("--silence-timeout", a.silence_s, "Seconds without a frame after which the board counts as silent")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--step-deadline", a.step_deadline_s,
                 "Seconds from a control step's start at which it returns the best plan it has, 0 for none "
                 "(default: the --config file's controller.step_deadline_s when above 0, else 0.010; "
                 "docs/controller.md, \"The step's deadline\")")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--command-copies", a.command_copies,
                 "Send each COMMAND this many times, the same datagram --command-copy-spacing apart; the board "
                 "applies the first to arrive (default: the --config file's controller.command_copies, else 2; "
                 "docs/protocol.md, \"Copies of a COMMAND\")")
      ->check(CLI::Range(1, nmpc::kMaxCommandCopies));
  app.add_option("--command-copy-spacing", a.command_copy_spacing_s,
                 "Seconds from one copy of a COMMAND to the next (default: the --config file's "
                 "controller.command_copy_spacing_s, else 0.002)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--no-figures", a.no_figures, "Skip response.png, timing.png and deadline.png");
  app.add_flag("--no-arm", a.no_arm, "Never ARM: watch the frames with the motor off (a first run)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : nmpc::kExitBadInput;
  }
  try {
    return RunController(a);
  } catch (...) {
    const nmpc::ErrorReport report = nmpc::ReportError(std::current_exception());
    fmt::print(stderr, "nmpc-controller: {}\n", report.message);
    return report.status;
  }
}
