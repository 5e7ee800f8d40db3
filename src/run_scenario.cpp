#include "src/run_scenario.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>

#include <fmt/format.h>

#include "plant/bullet_plant.hpp"
#include "plant/lumped_constants.hpp"
#include "plant/reference_plant.hpp"
#include "src/output_file.hpp"
#include "src/run_report.hpp"
#include "src/scenario_events.hpp"
#include "src/udp_run.hpp"

#ifndef NMPC_SOURCE_DIR
#define NMPC_SOURCE_DIR "."
#endif

namespace nmpc {
namespace fs = std::filesystem;

std::string PlotScript() { return std::string(NMPC_SOURCE_DIR) + "/scripts/plot_run.py"; }

namespace {

// Debian's interpreter, which python3-matplotlib belongs to, even when
// another python3 comes first on PATH.
std::string Python() {
  return fs::exists("/usr/bin/python3") ? std::string("/usr/bin/python3") : std::string("python3");
}

}  // namespace

std::unique_ptr<Plant> MakeScenarioPlant(const Scenario& sc) {
  if (sc.plant_model == "bullet") {
    BulletPlantOptions o;
    o.physics_rate_hz = sc.physics_rate_hz;
    auto plant = std::make_unique<BulletPlant>(sc.plant_parameters, o);
    // The plant holds the disturbance windows from the start.
    struct Disturbances final : EventEffects {
      BulletPlant* plant;
      explicit Disturbances(BulletPlant* p) : plant(p) {}
      void Disturb(const Disturbance& d) override { plant->AddDisturbance(d); }
    } effects(plant.get());
    for (const ScenarioEvent& e : sc.events) Dispatch(e, effects);
    return plant;
  }
  return std::make_unique<ReferencePlant>(DeriveLumpedConstants(sc.plant_parameters));
}

namespace {

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

}  // namespace

// The interpreter runs the script with the folder as its argument (no shell
// between, so any path is passed as it is).
void DrawFigures(const std::string& dir_name, const std::string& script) {
  const fs::path dir(dir_name);
  const std::string python = Python(), folder = dir.string();
  const std::string script_name = fs::relative(script, NMPC_SOURCE_DIR).string();
  const fs::path log = dir / "plot.log";
  posix_spawn_file_actions_t actions;
  if (posix_spawn_file_actions_init(&actions) != 0) throw std::runtime_error("figures: posix_spawn_file_actions_init failed");
  int err = posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (err == 0) err = posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::string arg0 = python, arg1 = script, arg2 = folder;
  char* argv[] = {arg0.data(), arg1.data(), arg2.data(), nullptr};
  pid_t pid = 0;
  if (err == 0) err = posix_spawnp(&pid, python.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (err != 0) {
    throw ToolError(fmt::format("figures failed: cannot run {} {} ({})", python, script, std::strerror(err)));
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error(fmt::format("figures: waitpid failed ({})", std::strerror(errno)));
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    fs::remove(log);
    return;
  }
  const std::string how = WIFEXITED(status)     ? fmt::format("exit status {}", WEXITSTATUS(status))
                          : WIFSIGNALED(status) ? fmt::format("killed by signal {}", WTERMSIG(status))
                                                : std::string("stopped");
  throw ToolError(fmt::format("figures failed ({}, {}):\n{}", script_name, how, Slurp(log)));
}

fs::path TemporaryBeside(const fs::path& target, const char* kind) {
  std::random_device rd;
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  return parent / fmt::format(".{}.{}-{:08x}", target.filename().string(), kind, rd());
}

// Puts the complete folder `from` at `to`: a folder already at `to` is
// moved aside first and removed only once `from` has taken its place (put
// back if that fails), so that `to` never holds a mixture of the two.
void ReplaceFolder(const fs::path& from, const fs::path& to) {
  fs::path old;
  if (fs::exists(fs::symlink_status(to))) {
    old = TemporaryBeside(to, "old");
    fs::rename(to, old);
  }
  try {
    fs::rename(from, to);
  } catch (...) {
    std::error_code ec;
    if (!old.empty()) fs::rename(old, to, ec);
    throw;
  }
  std::error_code ec;
  if (!old.empty()) fs::remove_all(old, ec);
  SyncFolder(to.has_parent_path() ? to.parent_path().string() : std::string("."));
}

std::vector<LoopSample> RunScenarioLoop(const Scenario& sc, NmpcController& controller, const ProgressFn& progress,
                                        BoardCounters* board_counters) {
  std::unique_ptr<Plant> plant = MakeScenarioPlant(sc);
  plant->Reset(sc.initial_state);
  EncoderPair encoders{QuadratureEncoder(sc.plant_parameters.encoders.cart_counts_per_rev,
                                         sc.plant_parameters.drive.pulley_radius_m),
                       QuadratureEncoder(sc.plant_parameters.encoders.pendulum_counts_per_rev)};
  encoders.cart.Reset(plant->cart_encoder_position());
  encoders.pendulum.Reset(sc.initial_state[kTheta]);

  LoopOptions options;
  options.duration_s = sc.duration_s;
  options.delay_mode = sc.delay_mode;
  options.fixed_delay_s = sc.compute_delay_s;
  options.link = sc.link;
  options.watchdog_timeout_s = sc.watchdog_timeout_s;
  options.pwm_full_scale = sc.pwm_full_scale;
  options.end_switch_m = sc.plant_parameters.rail.end_stop_m;
  options.rearm_after_frames = sc.rearm_after_frames;
  options.seed = sc.seed;
  options.events = sc.events;
  options.sensor_noise_p_counts = sc.sensor_noise ? sc.p_noise_counts : 0.0;
  options.sensor_noise_theta_counts = sc.sensor_noise ? sc.theta_noise_counts : 0.0;
  options.plausibility = sc.plausibility;
  options.excitation = sc.excitation;
  return RunClosedLoop(*plant, encoders, controller, options, progress, board_counters);
}

nlohmann::json BoardCountersJson(const BoardCounters& c) {
  return {{"applied", c.applied},
          {"ignored", c.ignored()},
          {"rejected", c.rejected_total()},
          {"stale", c.stale},
          {"watchdog_trips", c.watchdog_trips},
          {"plan_entries_used", c.plan_steps},
          {"plans_run_out", c.plans_run_out},
          {"older_plans_refused", c.older_plans_refused},
          {"copies", c.copies}};
}

RunOutcome RunScenario(const Scenario& sc, const std::string& out_dir, const ProgressFn& progress,
                       const RunExtras& extras) {
  if (sc.transport == Transport::kUdp) return RunScenarioOverUdp(sc, out_dir, extras, progress);
  NmpcController controller(DeriveLumpedConstants(sc.parameters), sc.controller);
  BoardCounters board;
  const std::vector<LoopSample> log = RunScenarioLoop(sc, controller, progress, &board);
  const nlohmann::json extra = {
      {"board_counters", BoardCountersJson(board)},
      {"controller_counters",
       {{"fallbacks_to_shifted_plan", controller.counters().fallbacks_to_shifted_plan},
        {"fallbacks_to_zero", controller.counters().fallbacks_to_zero},
        {"qp_failures", controller.counters().qp_failures},
        {"non_finite", controller.counters().non_finite}}}};
  return WriteRunFolder(sc, log, extra, out_dir, extras);
}

RunOutcome WriteRunFolder(const Scenario& sc, const std::vector<LoopSample>& log, const nlohmann::json& extra,
                          const std::string& out_dir, const RunExtras& extras,
                          const std::function<void(const std::string& dir)>& write_more) {
  const RunMetrics metrics = ComputeMetrics(log, sc, {.rig_log = extras.rig_log});
  RunOutcome outcome;
  outcome.summary = MakeSummary(sc, metrics, &outcome.pass);
  for (const auto& [key, value] : extra.items()) outcome.summary[key] = value;
  // A folder that cannot be made or written is the user's to put right
  // (--out names it): InputError, located at the folder. Its files go into
  // a temporary folder beside it, which becomes the run folder by a rename
  // once every file is complete; a run folder there before is replaced
  // only then.
  const fs::path target(out_dir);
  const fs::path tmp = TemporaryBeside(target, "tmp");
  try {
    if (target.has_parent_path()) fs::create_directories(target.parent_path());
    fs::create_directories(tmp);
  } catch (const fs::filesystem_error& e) {
    throw InputError({out_dir, 0, 0}, "cannot create the run folder: " + e.code().message());
  }
  const auto cannot_write = [&](const fs::path& file, const std::string& reason) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    const std::string name = file.parent_path() == tmp ? file.filename().string() : file.string();
    return InputError({out_dir, 0, 0}, fmt::format("cannot write the run folder: {}: {}", name, reason));
  };
  try {
    WriteLogCsv((tmp / "log.csv").string(), log);
    WriteTimingCsv((tmp / "timing.csv").string(), log);
    WriteHorizonCsv((tmp / "horizon.csv").string(), log);
    WritePredictionCsv((tmp / "prediction.csv").string(), metrics.prediction);
    WriteTextFile((tmp / "scenario.yaml").string(), ResolvedScenarioYaml(sc));
    fs::copy_file(sc.parameters_file, tmp / "parameters.yaml");
    if (write_more) write_more(tmp.string());
    WriteTextFile((tmp / "summary.json").string(), outcome.summary.dump(2) + "\n");
    if (extras.figures) DrawFigures(tmp.string(), PlotScript());
    if (extras.after_write) extras.after_write(tmp.string(), outcome);
    SyncFolder(tmp.string());
    ReplaceFolder(tmp, target);
  } catch (const WriteError& e) {
    throw cannot_write(e.path(), e.reason());
  } catch (const fs::filesystem_error& e) {
    throw cannot_write(e.path2().empty() ? e.path1() : e.path2(), e.code().message());
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
  outcome.out_dir = target.string();
  return outcome;
}

}  // namespace nmpc
