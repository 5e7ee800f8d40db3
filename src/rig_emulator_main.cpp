// rig-emulator: the board in software (docs/protocol.md): a scenario's
// plant in real time behind the board protocol, for nmpc-controller.
//   rig-emulator --scenario FILE [--port P] [--bind ADDR] [--out DIR] [--duration S]
//                [--set KEY=VALUE ...] [--rt-priority N] [--cpu K [--keep-cpu-awake]]
//                [--spin-margin-us U]
// Prints "rig-emulator: listening on ADDR:PORT" on stdout once it listens.
// Exit status: 0 the run ended (DISARM, the grace time, SIGINT/SIGTERM),
// 1 no controller armed it within --idle-timeout, 2 bad input, 3 internal
// error.

#include <signal.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "plant/input_error.hpp"
#include "src/cpu_keep_awake.hpp"
#include "src/exit_status.hpp"
#include "src/output_file.hpp"
#include "src/realtime.hpp"
#include "src/rig_emulator.hpp"
#include "src/rig_records.hpp"
#include "src/scenario.hpp"

namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnStopSignal(int) { g_stop.store(true, std::memory_order_relaxed); }

struct Args {
  std::string scenario, bind = "127.0.0.1", out;
  int port = 5555;
  double duration_s = 0.0;
  double idle_timeout_s = 30.0;
  std::vector<std::string> sets;
  int rt_priority = 80;
  int cpu = -1;
  bool keep_cpu_awake = false;
  double spin_margin_us = nmpc::RigEmulatorOptions{}.spin_margin_s * 1e6;
};

int RunEmulator(const Args& a) {
  std::vector<nmpc::SetOverride> sets;
  for (const std::string& s : a.sets) {
    const size_t eq = s.find('=');
    if (eq == std::string::npos || eq == 0) throw nmpc::InputError({"--set " + s, 0, 0}, "expected KEY.PATH=VALUE");
    sets.push_back({s.substr(0, eq), s.substr(eq + 1)});
  }
  const nmpc::Scenario sc = nmpc::LoadScenario(a.scenario, sets);
  nmpc::RigEmulatorOptions o;
  try {
    o.bind = nmpc::ParseUdpDevice(fmt::format("udp://{}:{}", a.bind, a.port == 0 ? 1 : a.port));
  } catch (const std::invalid_argument& e) {
    throw nmpc::InputError({"--bind", 0, 0}, e.what());
  }
  o.bind.port = static_cast<std::uint16_t>(a.port);
  o.duration_s = a.duration_s > 0.0 ? a.duration_s : sc.duration_s;
  o.idle_timeout_s = a.idle_timeout_s;
  o.spin_margin_s = a.spin_margin_us * 1e-6;
  const std::string out = a.out.empty() ? (std::filesystem::path("runs") / (sc.name + "-emulator")).string() : a.out;
  // Both files are opened here, under temporary names, so that a folder
  // that cannot be written stops the program before it listens; they take
  // their names only once complete.
  try {
    std::filesystem::create_directories(out);
  } catch (const std::filesystem::filesystem_error& e) {
    throw nmpc::InputError({out, 0, 0}, "cannot create the folder: " + e.code().message());
  }
  nmpc::StagedFile truth_file((std::filesystem::path(out) / "truth.csv").string());
  nmpc::StagedFile report_file((std::filesystem::path(out) / "emulator.json").string());

  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  nmpc::RigEmulator emulator(sc, o);
  for (const std::string& w : {nmpc::LockAndPrefaultMemory(), nmpc::UseFifoScheduling(a.rt_priority),
                               nmpc::PinToCpu(a.cpu)}) {
    if (!w.empty()) fmt::print(stderr, "rig-emulator: warning: {}\n", w);
  }
  // Until the run ends: a halted CPU would wake late for each tick.
  nmpc::CpuKeepAwake awake(a.keep_cpu_awake ? a.cpu : -1);
  if (!awake.warning().empty()) {
    fmt::print(stderr, "rig-emulator: warning: {}\n", awake.warning());
  } else if (awake.running()) {
    fmt::print(stderr, "rig-emulator: keeping CPU {} awake (a SCHED_IDLE spinner)\n", a.cpu);
  }
  fmt::print("rig-emulator: listening on {}\n", nmpc::ToString(emulator.local()));
  std::fflush(stdout);
  fmt::print(stderr, "rig-emulator: {} on the {} plant, {} us ticks, run of {} s once armed\n", sc.name,
             sc.plant_model, std::llround(sc.controller.sample_s * 1e6), o.duration_s);
  const nmpc::RigEmulatorReport r = emulator.Run(g_stop);
  awake.Stop();

  nmpc::WriteTruthCsv(truth_file.file(), r.truth, r.tick_late_s);
  std::vector<double> late_us;
  for (double l : r.all_tick_late_s) late_us.push_back(l * 1e6);
  const nmpc::BoardCounters& b = r.board;
  const nlohmann::json report = {
      {"end", nmpc::ToString(r.end)},
      {"ticks_of_run", r.truth.size()},
      {"tick_late_us",
       {{"p50", nmpc::Percentile(late_us, 0.5)},
        {"p99", nmpc::Percentile(late_us, 0.99)},
        {"max", late_us.empty() ? 0.0 : *std::max_element(late_us.begin(), late_us.end())},
        {"count", late_us.size()}}},
      {"board",
       {{"applied", b.applied}, {"ignored", b.ignored()}, {"rejected", b.rejected_total()},
        {"wrong_source", b.wrong_source}, {"stale", b.stale}, {"not_armed", b.not_armed},
        {"watchdog_trips", b.watchdog_trips}, {"plan_entries_used", b.plan_steps}, {"plans_run_out", b.plans_run_out},
        {"older_plans_refused", b.older_plans_refused}, {"copies", b.copies}}},
      {"link",
       {{"datagrams_in", r.datagrams_in}, {"datagrams_out", r.datagrams_out}, {"dropped_in", r.dropped_in},
        {"dropped_out", r.dropped_out}, {"duplicated", r.duplicated}, {"corrupted", r.corrupted},
        {"held_back", r.held_back}}}};
  report_file.file().Write(report.dump(2) + "\n");
  truth_file.Commit();
  report_file.Commit();
  fmt::print(stderr,
             "rig-emulator: {}: {} ticks of run, tick lateness p50 {:.0f} us p99 {:.0f} us max {:.0f} us; {} commands "
             "applied, {} ignored, {} rejected -> {}\n",
             nmpc::ToString(r.end), r.truth.size(), report["tick_late_us"]["p50"].get<double>(),
             report["tick_late_us"]["p99"].get<double>(), report["tick_late_us"]["max"].get<double>(), b.applied,
             b.ignored(), b.rejected_total(), out);
  return r.end == nmpc::RigEmulatorReport::End::kNeverArmed ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "rig-emulator: the board in software. Runs a scenario's plant (Bullet or CVODE) in real time behind the\n"
      "board protocol (docs/protocol.md), with the scenario's link impairments both ways, its events, and a\n"
      "truth log (DIR/truth.csv, DIR/emulator.json). The plant is held at its initial state until the first ARM.\n"
      "Exit status: 0 the run ended, 1 nobody armed it in time, 2 bad input, 3 internal error."};
  Args a;
  app.add_option("--scenario", a.scenario, "Scenario file (scenarios/README.md)")->required();
  app.add_option("--port", a.port, "UDP port to listen on; 0 picks a free one (printed)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  app.add_option("--bind", a.bind, "IPv4 address to listen on")->capture_default_str();
  app.add_option("--out", a.out, "Folder for truth.csv and emulator.json (default runs/<name>-emulator)");
  app.add_option("--duration", a.duration_s, "Seconds of run after the first ARM (default: the scenario's)")
      ->check(CLI::PositiveNumber);
  app.add_option("--idle-timeout", a.idle_timeout_s, "Give up when nobody arms the board for this long")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--set", a.sets, "Override one scenario key")->type_name("KEY.PATH=VALUE");
  app.add_option("--rt-priority", a.rt_priority, "SCHED_FIFO priority, 0 for none")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  CLI::Option* cpu = app.add_option("--cpu", a.cpu, "CPU to pin to (default: none)")->check(CLI::NonNegativeNumber);
  app.add_flag("--keep-cpu-awake", a.keep_cpu_awake,
               "Keep the --cpu CPU from idling until the run ends: a spinner thread on it at SCHED_IDLE, which any "
               "other thread preempts. For VMs whose idle CPUs halt and wake late (README, 'Running on the rig'); "
               "costs that CPU at 100 %")
      ->needs(cpu);
  app.add_option("--spin-margin-us", a.spin_margin_us,
                 "Busy-wait this long before each deadline instead of sleeping (at most this over the period of "
                 "a core); 0 sleeps only")
      ->check(CLI::Range(0.0, 5000.0))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : nmpc::kExitBadInput;
  }
  try {
    return RunEmulator(a);
  } catch (...) {
    const nmpc::ErrorReport report = nmpc::ReportError(std::current_exception());
    fmt::print(stderr, "rig-emulator: {}\n", report.message);
    return report.status;
  }
}
