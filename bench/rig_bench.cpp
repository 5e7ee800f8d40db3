// The rig path's two figures (README, "Benchmarks"):
//   rig_bench roundtrip [N]   loopback UDP round trip of a COMMAND-sized
//                             datagram, echoed by a thread on the other core
//   rig_bench run [SECONDS [PROGRAM_DIR]] [--keep-cpu-awake]
//                             rig-emulator (core 0) and nmpc-controller
//                             (core 1) on tip_disturbance for SECONDS of real
//                             time: frame-to-command latency against the
//                             control step's own solve time, misses, and the
//                             emulator's tick lateness; the programs of this
//                             build, or those in PROGRAM_DIR (to compare two
//                             builds in one window); with --keep-cpu-awake
//                             each program keeps its core awake
//   rig_bench floor [SECONDS] [--keep-cpu-awake]
//                             the machine's own floor: a bare loop of 25 ms
//                             absolute clock_nanosleeps at SCHED_FIFO 80 on
//                             core 1, memory locked, and its wake-up lateness;
//                             with --keep-cpu-awake a CpuKeepAwake spinner on
//                             core 1 too
// Each prints median, 99th percentile and max, and the load average.

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "src/cpu_keep_awake.hpp"
#include "src/rig_records.hpp"
#include "src/udp_socket.hpp"
#include "src/wire_protocol.hpp"

namespace {

void Pin(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  pthread_setaffinity_np(pthread_self(), sizeof set, &set);
}

void Report(const char* what, std::vector<double> us) {
  fmt::print("{:<44} median {:8.1f} us   p99 {:8.1f} us   max {:8.1f} us   (n = {})\n", what,
             nmpc::Percentile(us, 0.5), nmpc::Percentile(us, 0.99), *std::max_element(us.begin(), us.end()),
             us.size());
}

void PrintLoadAverage() {
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) == 3) fmt::print("load average {:.2f} {:.2f} {:.2f}\n", load[0], load[1], load[2]);
}

int Floor(double seconds, bool keep_awake) {
  sched_param p{};
  p.sched_priority = 80;
  if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) != 0) fmt::print(stderr, "warning: no SCHED_FIFO\n");
  Pin(1);
  mlockall(MCL_CURRENT | MCL_FUTURE);
  nmpc::CpuKeepAwake awake(keep_awake ? 1 : -1);
  if (!awake.warning().empty()) fmt::print(stderr, "warning: {}\n", awake.warning());
  const long period_ns = 25'000'000;
  const auto n = static_cast<size_t>(seconds * 1e9 / static_cast<double>(period_ns));
  std::vector<double> late;
  late.reserve(n);
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  for (size_t i = 0; i < n; ++i) {
    t.tv_nsec += period_ns;
    while (t.tv_nsec >= 1'000'000'000) {
      t.tv_nsec -= 1'000'000'000;
      ++t.tv_sec;
    }
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) != 0) {
    }
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    late.push_back(static_cast<double>(now.tv_sec - t.tv_sec) * 1e6 + static_cast<double>(now.tv_nsec - t.tv_nsec) / 1e3);
  }
  awake.Stop();
  PrintLoadAverage();
  Report(keep_awake ? "bare loop, FIFO 80, core 1 kept awake" : "bare loop: 25 ms absolute sleep, FIFO 80, core 1",
         late);
  return 0;
}

int RoundTrip(int n) {
  nmpc::UdpSocket a({0x7F000001u, 0}), b({0x7F000001u, 0});
  std::atomic<bool> done{false};
  std::thread echo([&] {
    Pin(1);
    nmpc::wire::DatagramBuffer buf{};
    nmpc::Endpoint from;
    while (!done.load()) {
      if (b.WaitReadable(nmpc::MonotonicSeconds() + 0.1) != nmpc::UdpSocket::Wait::kReadable) continue;
      while (const auto k = b.ReceiveFrom(buf, from)) b.SendTo({buf.data(), *k}, from);
    }
  });
  Pin(0);
  nmpc::wire::DatagramBuffer buf{};
  const std::size_t size = nmpc::wire::Encode({1, nmpc::wire::SingleCommand(1, 100)}, buf);
  std::vector<double> rtt;
  nmpc::Endpoint from;
  for (int i = 0; i < n + 100; ++i) {
    const double t0 = nmpc::MonotonicSeconds();
    a.SendTo({buf.data(), size}, b.local());
    while (!a.ReceiveFrom(buf, from)) a.WaitReadable(t0 + 1.0);
    if (i >= 100) rtt.push_back((nmpc::MonotonicSeconds() - t0) * 1e6);  // after 100 warm-up trips
  }
  done = true;
  echo.join();
  Report("loopback round trip (24-byte COMMAND)", rtt);
  return 0;
}

int Run(double seconds, const std::string& bin, bool keep_awake) {
  const std::string src = NMPC_SOURCE_DIR;
  const std::string dir = (std::filesystem::temp_directory_path() / fmt::format("rig-bench-{}", getpid())).string();
  std::filesystem::create_directories(dir);
  // The shipped scenario, re-arming after a trip (a stall of this machine
  // longer than the watchdog time would otherwise end the measurement).
  const std::string scenario = dir + "/tip_disturbance.yaml";
  {
    std::ifstream in(src + "/scenarios/tip_disturbance.yaml");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string relative = "params/rig.yaml";
    text.replace(text.find(relative), relative.size(), src + "/scenarios/params/rig.yaml");
    std::ofstream(scenario) << text << "link:\n  rearm_after_frames: 1\n";
  }
  const std::string cmd = fmt::format(
      "{0}/rig-emulator --scenario {1} --port 0 --out {2}/emulator --duration {3} --cpu 0{5} > {2}/port 2> "
      "{2}/emulator.log & sleep 0.5; "
      "{0}/nmpc-controller --device udp://127.0.0.1:$(sed -n 's/.*:\\([0-9]*\\)$/\\1/p' {2}/port) "
      "--parameters {4}/scenarios/params/rig.yaml --config {1} --duration {3} --cpu 1{5} --no-figures --out {2}/run "
      "2> {2}/controller.log; wait",
      bin, scenario, dir, seconds, src, keep_awake ? " --keep-cpu-awake" : "");
  fmt::print("running {} s of tip_disturbance over loopback (emulator on core 0, controller on core 1{}), {}...\n",
             seconds, keep_awake ? ", both kept awake" : "", bin);
  PrintLoadAverage();
  std::fflush(stdout);
  if (std::system(cmd.c_str()) != 0 || !std::filesystem::exists(dir + "/run/frames.csv")) {
    fmt::print(stderr, "the run failed; logs in {}\n", dir);
    return 1;
  }
  const std::vector<nmpc::FrameRecord> frames = nmpc::ReadFramesCsv(dir + "/run/frames.csv");
  std::vector<double> latency, solve, period;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (!frames[i].command_sent) continue;
    latency.push_back(frames[i].latency_s * 1e6);
    solve.push_back(frames[i].control.solve_time_s * 1e6);
    if (i > 0 && frames[i].seq == frames[i - 1].seq + 1) {
      period.push_back(std::abs(frames[i].received_s - frames[i - 1].received_s - 0.025) * 1e6);
    }
  }
  const std::vector<nmpc::TruthRecord> truth = nmpc::ReadTruthCsv(dir + "/emulator/truth.csv");
  std::vector<double> late;
  std::ifstream in(dir + "/emulator/truth.csv");
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) late.push_back(std::stod(line.substr(line.rfind(',') + 1)) * 1e6);
  const nlohmann::json s = nlohmann::json::parse(std::ifstream(dir + "/run/summary.json"));
  Report("control step (solve time), commanded frames", solve);
  Report("frame received to command sent", latency);
  Report("frame period jitter |period - 25 ms|", period);
  Report("emulator tick lateness", late);
  const nlohmann::json e = nlohmann::json::parse(std::ifstream(dir + "/emulator/emulator.json"));
  int truth_misses = 0;
  for (const nmpc::TruthRecord& r : truth) truth_misses += r.deadline_miss ? 1 : 0;
  fmt::print("deadline misses: {} (board-reported late commands {}, commands over 25 ms {}); commands arriving "
             "after the next tick (emulator) {}; watchdog trips {}; re-arms {}; records dropped {}\n",
             s["deadline_monitor"]["misses"].get<int>(), s["deadline_monitor"]["late_commands"].get<int>(),
             s["deadline_monitor"]["slow_commands"].get<int>(), truth_misses,
             e["board"]["watchdog_trips"].get<int>(), s["loop_counters"]["rearms"].get<int>(),
             s["ring"]["dropped"].get<int>());
  fmt::print("p99 latency minus p99 step: {:.1f} us; folders in {}\n",
             nmpc::Percentile(latency, 0.99) - nmpc::Percentile(solve, 0.99), dir);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args;
  bool keep_awake = false;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--keep-cpu-awake") {
      keep_awake = true;
    } else {
      args.emplace_back(argv[i]);
    }
  }
  const auto arg = [&](size_t i) -> const char* { return i < args.size() ? args[i].c_str() : nullptr; };
  const std::string mode = arg(0) ? arg(0) : "";
  if (mode == "roundtrip" && !keep_awake) return RoundTrip(arg(1) ? std::atoi(arg(1)) : 20000);
  if (mode == "run") return Run(arg(1) ? std::atof(arg(1)) : 60.0, arg(2) ? arg(2) : NMPC_PROGRAM_DIR, keep_awake);
  if (mode == "floor") return Floor(arg(1) ? std::atof(arg(1)) : 20.0, keep_awake);
  fmt::print(stderr,
             "usage: rig_bench roundtrip [N] | run [SECONDS [PROGRAM_DIR]] [--keep-cpu-awake] | floor [SECONDS] "
             "[--keep-cpu-awake]\n");
  return 2;
}
