#include "src/replay_main.hpp"

#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "plant/input_error.hpp"
#include "render/gl_context.hpp"  // RenderError
#include "render/run_recording.hpp"
#include "src/exit_status.hpp"
#include "src/output_file.hpp"
#include "src/replay.hpp"
#include "src/rig_records.hpp"
#include "src/run_scenario.hpp"

namespace nmpc {
namespace fs = std::filesystem;

namespace {

// nmpc-controller's frames.csv (in the folder, or in controller/ of a
// testbench run over UDP): the board's own dt for each seq.
std::string FramesFile(const std::string& dir) {
  for (const char* where : {"frames.csv", "controller/frames.csv"}) {
    const fs::path p = fs::path(dir) / where;
    if (fs::exists(p)) return p.string();
  }
  return {};
}

}  // namespace

ReplayCommand::ReplayCommand(CLI::App& app) {
  command_ = app.add_subcommand(
      "replay", "Feed a run folder's recorded measurements to the controller open loop and compare its commands");
  command_->add_option("RUN_DIR", dir_, "Run folder (testbench run or nmpc-controller)")->required();
  command_->add_option("--out", out_, "Folder for replay.csv, replay.json and replay.png (default RUN_DIR/replay)");
  command_->add_option("--set", sets_, "Override one key of the run's scenario.yaml, e.g. --set controller.horizon=40")
      ->type_name("KEY.PATH=VALUE");
  command_->add_option("--tolerance", tolerance_, "Largest |replayed - recorded| command that counts as equal (PWM)")
      ->check(CLI::NonNegativeNumber);
  command_->add_flag("--no-figures", no_figures_, "Skip replay.png");
}

int ReplayCommand::Run() const {
  if (!fs::is_directory(dir_)) throw InputError({dir_, 0, 0}, "not a run folder");
  // The run's own scenario, on the folder's copy of its parameter file.
  std::vector<SetOverride> sets;
  const fs::path params = fs::absolute(fs::path(dir_) / "parameters.yaml");
  if (!fs::exists(params)) throw InputError({params.string(), 0, 0}, "not found: not a run folder");
  sets.push_back({"plant.parameters", params.string()});
  for (const std::string& s : sets_) {
    const size_t eq = s.find('=');
    if (eq == std::string::npos) throw InputError({"--set " + s, 0, 0}, "expected KEY.PATH=VALUE");
    sets.push_back({s.substr(0, eq), s.substr(eq + 1)});
  }
  const Scenario sc = LoadScenario((fs::path(dir_) / "scenario.yaml").string(), sets);

  const RunRecording rec = LoadRunRecording(dir_);
  if (!rec.has_controller_view) {
    throw RenderError(dir_ + "/log.csv:1: no p_meas, theta_meas, u, set_point or status column");
  }
  for (const RecordedSample& s : rec.samples) {
    if (s.status == "open_loop") {
      throw RenderError(dir_ + "/log.csv: an open-loop (excitation) run: no controller commands to replay");
    }
  }
  static_assert(kMaxRecordedIntervals == static_cast<size_t>(kEkfMaxSamplesPredicted));
  std::vector<LoggedSample> log;
  for (const RecordedSample& s : rec.samples) {
    log.push_back({s.t, s.status, s.p_measured, s.theta_measured, s.set_point_m, s.u_command,
                   rec.has_u_in_force ? std::optional<double>(s.u_in_force) : std::nullopt,
                   rec.has_u_intervals ? std::optional<std::vector<double>>(s.u_intervals) : std::nullopt,
                   s.step_deadline});
  }
  std::vector<ReplayFrame> frames = ReplayFramesOf(log, sc);
  // A rig's log.csv has nominal sample times; the board's clock is in frames.csv.
  const std::string frames_path = FramesFile(dir_);
  if (const std::string& path = frames_path; !path.empty()) {
    // One row a handled frame, in the order of log.csv's handled rows.
    const std::vector<FrameRecord> board = ReadFramesCsv(path);
    size_t next = 0;
    for (ReplayFrame& f : frames) {
      if (!f.handled) continue;
      if (next == board.size()) break;
      f.dt_s = board[next++].dt_s;
    }
    long handled = 0;
    for (const ReplayFrame& f : frames) handled += f.handled;
    if (static_cast<long>(board.size()) != handled) {
      throw InputError({path, 0, 0}, fmt::format("{} frames, but log.csv has {} handled ones", board.size(), handled));
    }
  }
  const ReplayResult r = Replay(sc, frames, tolerance_, DeadlineOnModelledClock(sc, !frames_path.empty()));

  const std::string out = out_.empty() ? (fs::path(dir_) / "replay").string() : out_;
  try {
    fs::create_directories(out);
  } catch (const fs::filesystem_error& e) {
    throw InputError({out, 0, 0}, "cannot create the replay folder: " + e.code().message());
  }
  nlohmann::json j = {
      {"run", dir_},
      {"compared", r.compared},
      {"max_abs_difference", r.max_abs_diff},
      {"rms_difference", r.rms_diff},
      {"tolerance", r.tolerance},
      {"first_beyond_tolerance",
       r.first_beyond < 0 ? nlohmann::json(nullptr)
                          : nlohmann::json{{"sample", r.first_beyond},
                                           {"t", frames[static_cast<size_t>(r.first_beyond)].t},
                                           {"recorded", frames[static_cast<size_t>(r.first_beyond)].u_recorded},
                                           {"replayed", r.u_replayed[static_cast<size_t>(r.first_beyond)]}}},
      {"pass", r.pass()},
      {"step_deadline",
       {{"clock", r.deadline_modelled ? "modelled" : "wall (not replayed: the replay runs without a deadline)"},
        {"stopped", r.deadline_stopped},
        {"hit", r.deadline_hit},
        {"first",
         r.first_deadline < 0 ? nlohmann::json(nullptr)
                              : nlohmann::json{{"sample", r.first_deadline},
                                               {"t", frames[static_cast<size_t>(r.first_deadline)].t},
                                               {"outcome", frames[static_cast<size_t>(r.first_deadline)].step_deadline}}}}}};
  try {
    OutputFile csv((fs::path(out) / "replay.csv").string());
    csv.Print("t,u_recorded,u_replayed,difference\n");
    for (size_t i = 0; i < frames.size(); ++i) {
      if (!frames[i].stepped) {
        csv.Print("{:.17g},,,\n", frames[i].t);
        continue;
      }
      csv.Print("{:.17g},{:.17g},{:.17g},{:.17g}\n", frames[i].t, frames[i].u_recorded, r.u_replayed[i],
                r.u_replayed[i] - frames[i].u_recorded);
    }
    csv.Close();
    WriteTextFile((fs::path(out) / "replay.json").string(), j.dump(2) + "\n");
  } catch (const WriteError& e) {
    throw InputError({out, 0, 0}, fmt::format("cannot write the replay folder: {}: {}", e.path(), e.reason()));
  }
  if (!no_figures_) DrawFigures(out, PlotScript());

  fmt::print("  compared {} commands: max |difference| {:.3g}, RMS {:.3g} (tolerance {:.3g})\n", r.compared,
             r.max_abs_diff, r.rms_diff, r.tolerance);
  if (r.first_beyond >= 0) {
    const size_t k = static_cast<size_t>(r.first_beyond);
    fmt::print("  first beyond the tolerance: sample {} (t = {:.6g} s), recorded {:.17g}, replayed {:.17g}\n", k,
               frames[k].t, frames[k].u_recorded, r.u_replayed[k]);
  }
  if (!rec.has_u_intervals) {
    fmt::print("  warning: log.csv has no u_intervals column (a folder written before it): the steps' interval "
               "inputs are rebuilt as the loop has them while every frame and command arrives in time, so from the "
               "first lost or late one on the commands may differ for that reason\n");
  }
  if (r.first_deadline >= 0) {
    const ReplayFrame& f = frames[static_cast<size_t>(r.first_deadline)];
    if (r.deadline_modelled) {
      fmt::print("  the step's deadline touched {} recorded steps ({} hit, {} stopped; the first at t = {:.6g} s, {}): "
                 "replayed on the modelled clock, as recorded\n",
                 r.deadline_hit + r.deadline_stopped, r.deadline_hit, r.deadline_stopped, f.t, f.step_deadline);
    } else {
      fmt::print("  warning: the step's deadline, on the wall clock, touched {} recorded steps ({} hit, {} stopped; "
                 "the first at t = {:.6g} s, {}): the replay runs without a deadline, so its commands may differ "
                 "from there on for that reason\n",
                 r.deadline_hit + r.deadline_stopped, r.deadline_hit, r.deadline_stopped, f.t, f.step_deadline);
    }
  }
  fmt::print("{}: replay of {} -> {}\n", r.pass() ? "PASS" : "FAIL", dir_, out);
  return r.pass() ? kExitPass : kExitFail;
}

}  // namespace nmpc
