// libFuzzer target for the run-folder reader behind `testbench render`
// (LoadRunRecording: log.csv, horizon.csv), built and run by
// scripts/fuzz.sh with ASan and UBSan.
//
// The input is log.csv up to its first NUL byte and horizon.csv after it
// (no NUL: no horizon.csv), written into a folder of this process. For any
// bytes: the reader either returns a recording or throws RenderError,
// nothing else; and a recording it returns is one the renderer can draw:
// at least two samples, finite and strictly increasing times, a finite
// positive sample interval and duration, a finite state and PWM at every
// sample and between samples (StateAt), horizons of equal length in p
// and theta, and at most kMaxRecordedIntervals finite interval inputs a
// sample (log.csv's u_intervals).

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "render/gl_context.hpp"
#include "render/run_recording.hpp"

namespace {

namespace fs = std::filesystem;

void Check(bool ok) {
  if (!ok) std::abort();
}

const fs::path& Folder() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("nmpc_run_folder_fuzz." + std::to_string(getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

void Write(const fs::path& path, const char* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(data, static_cast<std::streamsize>(size));
  Check(static_cast<bool>(out));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const char* bytes = reinterpret_cast<const char*>(data);
  const fs::path& dir = Folder();
  std::size_t split = 0;
  while (split < size && bytes[split] != '\0') ++split;
  Write(dir / "log.csv", bytes, split);
  std::error_code ec;
  fs::remove(dir / "horizon.csv", ec);
  if (split < size) Write(dir / "horizon.csv", bytes + split + 1, size - split - 1);

  nmpc::RunRecording r;
  try {
    r = nmpc::LoadRunRecording(dir.string());
  } catch (const nmpc::RenderError&) {
    return 0;
  }
  Check(r.samples.size() >= 2);
  Check(std::isfinite(r.sample_s) && r.sample_s > 0.0);
  Check(std::isfinite(r.duration_s()) && r.duration_s() > 0.0);
  for (std::size_t i = 0; i < r.samples.size(); ++i) {
    const nmpc::RecordedSample& s = r.samples[i];
    Check(std::isfinite(s.t) && std::isfinite(s.p) && std::isfinite(s.theta) && std::isfinite(s.u));
    if (i > 0) Check(s.t > r.samples[i - 1].t);
    Check(s.horizon_p.size() == s.horizon_theta.size());
    Check(s.u_intervals.size() <= nmpc::kMaxRecordedIntervals);
    for (double u : s.u_intervals) Check(std::isfinite(u));
  }
  auto check_state_at = [&r](double t) {
    const nmpc::RecordedState st = nmpc::StateAt(r, t);
    Check(st.last != nullptr && std::isfinite(st.p) && std::isfinite(st.theta) && std::isfinite(st.u));
  };
  check_state_at(r.samples.front().t - 1.0);
  check_state_at(r.samples.back().t + 1.0);
  for (std::size_t i = 0; i < r.samples.size(); ++i) {
    check_state_at(r.samples[i].t);
    if (i + 1 == r.samples.size()) continue;
    const double gap = r.samples[i + 1].t - r.samples[i].t;  // overflows only for times near the double's limit
    if (std::isfinite(gap)) check_state_at(r.samples[i].t + 0.5 * gap);
  }
  return 0;
}
