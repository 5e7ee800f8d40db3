// The run-folder reader behind `testbench render` (render/run_recording.hpp):
// the state between two samples, against the straight line between them.

#include "render/run_recording.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

namespace nmpc {
namespace {

namespace fs = std::filesystem;

// A run folder holding only this log.csv.
std::string FolderWithLog(const std::string& name, const std::string& log) {
  const fs::path dir = fs::path(::testing::TempDir()) / name;
  fs::create_directories(dir);
  std::ofstream(dir / "log.csv", std::ios::binary | std::ios::trunc) << log;
  return dir.string();
}

TEST(RunRecording, StateBetweenSamplesIsOnTheLineBetweenThem) {
  const RunRecording r = LoadRunRecording(FolderWithLog(
      "run_recording_line", "t,p,theta,u_applied,sqp_iterations\n0,0.1,3,0.25,4\n0.025,0.3,2,-0.5,3\n"));
  ASSERT_EQ(r.samples.size(), 2u);
  const RecordedState mid = StateAt(r, 0.00625);  // a quarter of the way
  EXPECT_DOUBLE_EQ(mid.p, 0.1 + 0.25 * (0.3 - 0.1));
  EXPECT_DOUBLE_EQ(mid.theta, 3.0 + 0.25 * (2.0 - 3.0));
  EXPECT_EQ(mid.u, 0.25);  // the PWM is held, not interpolated
  EXPECT_EQ(StateAt(r, -1.0).p, 0.1);
  EXPECT_EQ(StateAt(r, 1.0).p, 0.3);
}

TEST(RunRecording, StateBetweenFiniteExtremesStaysFinite) {
  // b - a overflows to -inf here; the fuzzer's run_folder target found it.
  const RunRecording r = LoadRunRecording(FolderWithLog(
      "run_recording_extremes", "t,p,theta,u_applied,sqp_iterations\n0,1e308,-1.7e308,0,1\n1,-1e308,1.7e308,0,1\n"));
  for (const double t : {0.25, 0.5, 0.75}) {
    const RecordedState s = StateAt(r, t);
    EXPECT_TRUE(std::isfinite(s.p) && std::isfinite(s.theta)) << "t = " << t << ": p " << s.p << ", theta " << s.theta;
  }
  EXPECT_EQ(StateAt(r, 0.5).p, 0.0);
  EXPECT_EQ(StateAt(r, 0.5).theta, 0.0);
}

}  // namespace
}  // namespace nmpc
