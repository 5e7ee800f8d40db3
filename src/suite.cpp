#include "src/suite.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>

#include <fmt/format.h>

#include "plant/yaml_reader.hpp"

namespace nmpc {
namespace fs = std::filesystem;
using nlohmann::json;

std::vector<std::string> SuiteFiles(const std::vector<std::string>& paths) {
  Diagnostics diagnostics;
  std::vector<std::string> files;
  for (const std::string& path : paths) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
      std::vector<std::string> found;
      for (const fs::directory_entry& entry : fs::directory_iterator(path, ec)) {
        const std::string ext = entry.path().extension().string();
        if ((ext == ".yaml" || ext == ".yml") && entry.is_regular_file(ec)) found.push_back(entry.path().string());
      }
      if (ec) {
        diagnostics.Add({path, 0, 0}, "cannot read the folder: " + ec.message());
        continue;
      }
      if (found.empty()) diagnostics.Add({path, 0, 0}, "no scenario files (*.yaml) in this folder");
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else if (fs::is_regular_file(path, ec)) {
      files.push_back(path);
    } else {
      diagnostics.Add({path, 0, 0}, "no such scenario file or folder");
    }
  }
  diagnostics.ThrowIfAny();
  return files;
}

std::vector<Scenario> LoadSuite(const std::vector<std::string>& files) {
  Diagnostics diagnostics;
  std::vector<Scenario> scenarios;
  std::map<std::string, std::string> file_of_name;
  for (const std::string& file : files) {
    try {
      Scenario sc = LoadScenario(file);
      const auto [it, fresh] = file_of_name.emplace(sc.name, file);
      if (!fresh) {
        diagnostics.Add({file, 0, 0}, fmt::format("scenario name '{}' is also that of {}; each run folder is "
                                                  "named after its scenario",
                                                  sc.name, it->second));
      }
      scenarios.push_back(std::move(sc));
    } catch (const InputError& e) {
      diagnostics.Add(e);
    }
  }
  diagnostics.ThrowIfAny();
  return scenarios;
}

int SuiteResult::failed() const {
  return static_cast<int>(std::count_if(cases.begin(), cases.end(), [](const SuiteCaseResult& c) { return !c.pass; }));
}

SuiteResult RunSuite(const std::vector<Scenario>& scenarios, const SuiteOptions& options,
                     const RunsProgressFn& progress) {
  SuiteResult result;
  result.cases.resize(scenarios.size());
  const auto start = std::chrono::steady_clock::now();
  RunInParallel(
      scenarios.size(), options.jobs,
      [&](size_t i) {
        const Scenario& sc = scenarios[i];
        const auto run_start = std::chrono::steady_clock::now();
        const RunOutcome outcome = RunScenario(sc, (fs::path(options.out_dir) / sc.name).string(), {}, options.extras);
        SuiteCaseResult& c = result.cases[i];
        c.name = sc.name;
        c.file = sc.source_file;
        c.out_dir = outcome.out_dir;
        c.pass = outcome.pass;
        c.summary = outcome.summary;
        c.figures = options.extras.figures;
        c.video = options.video;
        c.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - run_start).count();
        return c.pass;
      },
      progress);
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

std::vector<std::string> FailedExpectations(const json& summary) {
  std::vector<std::string> out;
  if (!summary.contains("expectations")) return out;
  for (const json& e : summary["expectations"]) {
    if (e.value("pass", true)) continue;
    const std::string name = e["name"].get<std::string>();
    if (e["kind"] == "equal") {
      out.push_back(fmt::format("{} {} (limit == {})", name, e["value"].get<std::string>(),
                                e["limit"].get<std::string>()));
    } else {
      out.push_back(fmt::format("{} {:.6g} (limit {} {:.6g})", name, e["value"].get<double>(),
                                e["kind"] == "at_least" ? ">=" : "<=", e["limit"].get<double>()));
    }
  }
  return out;
}

}  // namespace nmpc
