// frames.csv against the FrameRecords it was written from: every field the
// testbench's UDP run joins into its run folder reads back as written, the
// plausibility stop included.

#include "src/rig_records.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace nmpc {
namespace {

TEST(RigRecords, FramesCsvReadsBackTheFramesAndThePlausibilityStop) {
  std::vector<FrameRecord> written(3);
  for (size_t i = 0; i < written.size(); ++i) {
    FrameRecord& r = written[i];
    r.seq = static_cast<std::uint32_t>(7 + i);
    r.board_time_us = 25000 * (i + 1);
    r.p_measured = 0.1 * static_cast<double>(i) + 1.0 / 3.0;
    r.control.u = -0.2 / 7.0;
    r.latency_s = 1.25e-4;
  }
  written[1].stop = {StopReason::kCartSpeed, 14.718852455920304, 11.25};
  written[1].stopped = true;
  written[2].stopped = true;
  const std::string path = ::testing::TempDir() + "/rig_records_frames.csv";
  {
    OutputFile f(path);
    WriteFramesCsvHeader(f);
    for (const FrameRecord& r : written) WriteFramesCsvRow(f, r);
    f.Close();
  }
  const std::vector<FrameRecord> read = ReadFramesCsv(path);
  ASSERT_EQ(read.size(), written.size());
  for (size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].seq, written[i].seq);
    EXPECT_EQ(read[i].board_time_us, written[i].board_time_us);
    EXPECT_EQ(read[i].p_measured, written[i].p_measured);
    EXPECT_EQ(read[i].control.u, written[i].control.u);
    EXPECT_EQ(read[i].stop.reason, written[i].stop.reason) << i;
    EXPECT_EQ(read[i].stop.value, written[i].stop.value) << i;
    EXPECT_EQ(read[i].stop.bound, written[i].stop.bound) << i;
    EXPECT_EQ(read[i].stopped, written[i].stopped) << i;
  }
}

}  // namespace
}  // namespace nmpc
