#include "src/identify_main.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "plant/input_error.hpp"
#include "src/exit_status.hpp"
#include "src/identify.hpp"
#include "src/identify_report.hpp"
#include "src/output_file.hpp"
#include "src/parameter_file_edit.hpp"

namespace nmpc {
namespace {

std::vector<std::string> SplitKeys(const std::string& text) {
  std::vector<std::string> keys;
  size_t start = 0;
  for (;;) {
    const size_t comma = text.find(',', start);
    const std::string key = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (key.empty()) throw InputError({"--free", 0, 0}, fmt::format("'{}': an empty key in the list", text));
    keys.push_back(key);
    if (comma == std::string::npos) return keys;
    start = comma + 1;
  }
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError({path, 0, 0}, "cannot open the parameter file");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

IdentifyCommand::IdentifyCommand(CLI::App& app) {
  command_ = app.add_subcommand(
      "identify", "Fit physical parameters to recorded runs (eq. (17) with Coulomb friction, Ceres; docs/identify.md)");
  command_->add_option("RUN_DIR", runs_, "Run folders (testbench or nmpc-controller) with log.csv")
      ->required()
      ->check(CLI::ExistingDirectory);
  command_->add_option("--parameters", parameters_, "The nominal parameter file (docs/parameters.md)")->required();
  command_->add_option("--free", free_, "The keys to fit, comma-separated, e.g. pendulum.rod_mass_kg,motor.resistance_ohm")
      ->required()
      ->type_name("KEY,KEY,...");
  command_->add_option("--out", out_, "The identified parameter file to write; the report goes beside it as .json")
      ->required();
  command_->add_option("--segment-s", segment_s_, "Length of the segments the runs are cut into (s)")
      ->check(CLI::Range(0.05, 600.0));
  command_->add_option("--substeps", substeps_, "RK4 steps a sample")->check(CLI::Range(1, 1000));
}

bool IdentifyCommand::parsed() const { return command_->parsed(); }

int IdentifyCommand::Run() const {
  IdentifyInputs in;
  in.runs = runs_;
  in.parameters_file = parameters_;
  in.output_file = out_;
  in.options.free_keys = SplitKeys(free_);
  in.options.segment_s = segment_s_;
  in.options.substeps = substeps_;

  // Every input is read and checked before anything is written.
  const std::filesystem::path folder = std::filesystem::path(out_).parent_path();
  if (!folder.empty() && !std::filesystem::is_directory(folder)) {
    throw InputError({out_, 0, 0}, fmt::format("cannot write: no folder '{}'", folder.string()));
  }
  const PhysicalParameters nominal = LoadPhysicalParameters(parameters_);
  const std::string text = ReadText(parameters_);
  std::vector<RecordedSegment> segments;
  for (const std::string& dir : runs_) {
    const std::vector<RecordedSegment> cut = CutSegments(LoadRunRecording(dir), segment_s_);
    if (cut.empty()) {
      throw InputError({dir + "/log.csv", 0, 0},
                       fmt::format("too short for one segment of {} s (--segment-s)", segment_s_));
    }
    segments.insert(segments.end(), cut.begin(), cut.end());
  }
  fmt::print(stderr, "testbench: identify {} parameters from {} runs, {} segments of {} s\n",
             in.options.free_keys.size(), runs_.size(), segments.size(), segment_s_);
  const IdentifyResult r = Identify(segments, nominal, in.options);

  std::vector<std::pair<std::string, double>> values;
  for (const ParameterEstimate& e : r.parameters) values.emplace_back(e.key, e.estimate);
  const ParameterFileEdit edit = EditParameterFile(text, parameters_, values, IdentifyHeader(r, in));
  if (edit.rewritten) {
    fmt::print(stderr, "testbench: {}'s layout could not be edited in place; {} lists every key, without its comments\n",
               parameters_, out_);
  }
  const std::string json_path = IdentifyJsonPath(out_);
  // Both files under temporary names first; the report is renamed before
  // the parameter file, and removed again if that rename fails.
  StagedFile yaml(out_), report(json_path);
  yaml.file().Write(edit.text);
  report.file().Write(IdentifyJson(r, in).dump(2) + "\n");
  report.Commit();
  try {
    yaml.Commit();
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(json_path, ec);
    throw;
  }
  SyncFolder(folder.empty() ? std::string(".") : folder.string());

  fmt::print("{}", IdentifyTable(r));
  if (!r.converged) fmt::print("  solver: {}\n", r.termination);
  fmt::print("{} ({})\n", out_, json_path);
  return kExitPass;
}

}  // namespace nmpc
