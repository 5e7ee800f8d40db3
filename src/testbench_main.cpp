// testbench: runs NMPC scenarios against simulated plants.
//   testbench run FILE [--out DIR] [--set key.path=value ...] [--no-figures]
//   testbench render RUN_DIR [--out FILE]
//   testbench keys   (the scenario keys, as scenarios/README.md lists them)
//   testbench sweep SWEEP.yaml [--out DIR] [--jobs N] [--shard K/N] [--no-figures]
//   testbench sweep-merge DIR... --out DIR [--no-figures]
//   testbench replay RUN_DIR [--out DIR] [--set key.path=value ...] [--tolerance X] [--no-figures]
//   testbench identify RUN_DIR... --parameters FILE --free KEY,... --out FILE
//   testbench suite DIR_OR_FILE... [--out DIR] [--jobs N] [--junit FILE] [--video] [--no-figures]
// Exit status: src/exit_status.hpp.

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "plant/input_error.hpp"
#include "render/render_video.hpp"
#include "src/exit_status.hpp"
#include "src/run_scenario.hpp"
#include "src/scenario.hpp"
#include "src/identify_main.hpp"
#include "src/replay_main.hpp"
#include "src/suite_main.hpp"
#include "src/sweep_main.hpp"

namespace {

using nmpc::kExitBadInput;
using nmpc::kExitFail;

void DrawProgress(double fraction) {
  constexpr int kWidth = 40;
  const int filled = static_cast<int>(fraction * kWidth + 0.5);
  std::fprintf(stderr, "\r  [%s%s] %3d%%", std::string(static_cast<size_t>(filled), '#').c_str(),
               std::string(static_cast<size_t>(kWidth - filled), '.').c_str(),
               static_cast<int>(fraction * 100.0 + 0.5));
  if (fraction >= 1.0) std::fputc('\n', stderr);
  std::fflush(stderr);
}

struct RunArgs {
  std::string file;
  std::string out;
  std::vector<std::string> sets;
  bool no_figures = false;
  bool video = false;
};

struct VideoArgs {
  int width = 1280, height = 720, fps = 30;
};

nmpc::RenderVideoOptions VideoOptionsFrom(const VideoArgs& v, bool tty) {
  nmpc::RenderVideoOptions o;
  o.video.width = v.width;
  o.video.height = v.height;
  o.video.fps = v.fps;
  if (tty) o.progress = DrawProgress;
  return o;
}

int Run(const RunArgs& a, const VideoArgs& v) {
  std::vector<nmpc::SetOverride> sets;
  for (const std::string& s : a.sets) {
    const size_t eq = s.find('=');
    if (eq == std::string::npos || eq == 0) {
      fmt::print(stderr, "--set {}: expected KEY.PATH=VALUE\n", s);
      return kExitBadInput;
    }
    sets.push_back({s.substr(0, eq), s.substr(eq + 1)});
  }
  const nmpc::Scenario sc = nmpc::LoadScenario(a.file, sets);
  const std::string out = a.out.empty() ? (std::filesystem::path("runs") / sc.name).string() : a.out;
  const bool tty = isatty(fileno(stderr)) != 0;
  fmt::print(stderr, "testbench: {} on the {} plant, {} s\n", sc.name, sc.plant_model, sc.duration_s);
  nmpc::RunExtras extras;
  extras.figures = !a.no_figures;
  if (a.video) {
    extras.after_write = [&](const std::string& dir, const nmpc::RunOutcome&) {
      fmt::print(stderr, "testbench: rendering video.mp4 ({}x{} at {} fps)\n", v.width, v.height, v.fps);
      nmpc::RenderVideo(nmpc::LoadRunRecording(dir), dir + "/video.mp4", VideoOptionsFrom(v, tty));
    };
  }
  const nmpc::RunOutcome r =
      nmpc::RunScenario(sc, out, tty ? nmpc::ProgressFn(DrawProgress) : nmpc::ProgressFn(), extras);
  for (const auto& e : r.summary["expectations"]) {
    const char* ok = e["pass"].get<bool>() ? "ok" : "FAIL";
    if (e["kind"] == "equal") {  // a named value (stop_reason)
      fmt::print("  {:<24} {:>12} == {:<10} {}\n", e["name"].get<std::string>(), e["value"].get<std::string>(),
                 e["limit"].get<std::string>(), ok);
      continue;
    }
    const std::string name = e.contains("horizon")  // a prediction error's, at its horizon
                                 ? fmt::format("{} h={}", e["name"].get<std::string>(), e["horizon"].get<int>())
                                 : e["name"].get<std::string>();
    fmt::print("  {:<24} {:>12.6g} {} {:<10.6g} {}\n", name,
               e["value"].get<double>(), e["kind"] == "at_least" ? ">=" : "<=",
               e["limit"].get<double>(), ok);
  }
  fmt::print("{}: {} -> {}\n", r.pass ? "PASS" : "FAIL", sc.name, r.out_dir);
  return r.pass ? nmpc::kExitPass : kExitFail;
}

int Render(const std::string& dir, std::string out, const VideoArgs& v) {
  if (out.empty()) out = dir + "/video.mp4";
  const nmpc::RunRecording rec = nmpc::LoadRunRecording(dir);
  const bool tty = isatty(fileno(stderr)) != 0;
  fmt::print(stderr, "testbench: rendering {} ({:.2f} s, {} frames at {}x{})\n", out, rec.duration_s(),
             nmpc::VideoFrameCount(rec, v.fps), v.width, v.height);
  nmpc::RenderVideo(rec, out, VideoOptionsFrom(v, tty));
  fmt::print("{}\n", out);
  return nmpc::kExitPass;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"testbench: NMPC of a cart-pole pendulum against simulated plants.\n"
               "Exit status: 0 every expectation holds, 1 one fails, 2 bad input (a scenario,\n"
               "parameter file, option or run folder that is wrong, an output folder that cannot\n"
               "be written, python3/matplotlib or OSMesa missing), 3 internal error (a bug)."};
  app.require_subcommand(1);
  RunArgs args;
  CLI::App* run = app.add_subcommand("run", "Run one scenario file and write a run folder");
  run->add_option("FILE", args.file, "Scenario YAML file (format: scenarios/README.md)")->required();
  run->add_option("--out", args.out, "Run folder to write (default runs/<scenario name>)");
  run->add_option("--set", args.sets, "Override one scenario key, e.g. --set controller.horizon=80")
      ->type_name("KEY.PATH=VALUE");
  run->add_flag("--no-figures", args.no_figures, "Skip response.png, timing.png and prediction.png");
  run->add_flag("--video", args.video, "Also render video.mp4 into the run folder");
  VideoArgs video;
  std::string render_dir, render_out;
  CLI::App* render = app.add_subcommand("render", "Render a saved run folder (or a rig log) to an MP4");
  render->add_option("RUN_DIR", render_dir, "Run folder with log.csv (horizon.csv, scenario.yaml optional)")
      ->required()->check(CLI::ExistingDirectory);
  render->add_option("--out", render_out, "Video file to write (default RUN_DIR/video.mp4)");
  CLI::App* keys = app.add_subcommand("keys", "Print every scenario key as markdown (scenarios/README.md)");
  nmpc::SweepCommands sweep_commands(app);
  nmpc::ReplayCommand replay_command(app);
  nmpc::IdentifyCommand identify_command(app);
  nmpc::SuiteCommand suite_command(app);
  for (CLI::App* sub : {run, render}) {
    sub->add_option("--width", video.width, "Video width in pixels (even)")->check(CLI::Range(64, 7680));
    sub->add_option("--height", video.height, "Video height in pixels (even)")->check(CLI::Range(64, 4320));
    sub->add_option("--fps", video.fps, "Frames per second")->check(CLI::Range(1, 240));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }
  try {
    if (*run) return Run(args, video);
    if (*render) return Render(render_dir, render_out, video);
    if (sweep_commands.parsed()) return sweep_commands.Run();
    if (replay_command.parsed()) return replay_command.Run();
    if (identify_command.parsed()) return identify_command.Run();
    if (suite_command.parsed()) return suite_command.Run();
    if (*keys) {
      fmt::print("{}", nmpc::ScenarioKeyReference());
      return nmpc::kExitPass;
    }
  } catch (...) {
    const nmpc::ErrorReport report = nmpc::ReportError(std::current_exception());
    fmt::print(stderr, "{}\n", report.message);
    return report.status;
  }
  return nmpc::kExitPass;
}
