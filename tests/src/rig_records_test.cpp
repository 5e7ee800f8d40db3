// frames.csv against the FrameRecords it was written from: every field the
// testbench's UDP run joins into its run folder reads back as written, the
// plausibility stop and the inputs the step was given included; a file
// without the input columns reads as none, a malformed one is an error at
// its line and column.

#include "src/rig_records.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "plant/input_error.hpp"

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
    r.control.u_in_force = 0.5 / 3.0 - static_cast<double>(i);
  }
  // The interval inputs: one, none (a frame without a step), all eight.
  written[0].control.intervals = 1;
  written[0].control.u_intervals[0] = -1.0 / 3.0;
  for (int k = 0; k < kEkfMaxSamplesPredicted; ++k) {
    written[2].control.u_intervals[static_cast<size_t>(k)] = 0.1 * k - 1.0 / 7.0;
  }
  written[2].control.intervals = kEkfMaxSamplesPredicted;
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
    EXPECT_EQ(read[i].control.u_in_force, written[i].control.u_in_force) << i;
    ASSERT_EQ(read[i].control.intervals, written[i].control.intervals) << i;
    for (int k = 0; k < read[i].control.intervals; ++k) {
      EXPECT_EQ(read[i].control.u_intervals[static_cast<size_t>(k)], written[i].control.u_intervals[static_cast<size_t>(k)])
          << i << " " << k;
    }
  }
}

// The lines of a file, header first.
std::vector<std::string> Lines(const std::string& path) {
  std::vector<std::string> out;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

void WriteLines(const std::string& path, const std::vector<std::string>& lines) {
  std::ofstream out(path, std::ios::trunc);
  for (const std::string& line : lines) out << line << "\n";
}

TEST(RigRecords, FramesCsvWithoutTheInputColumnsReadsAsNoInputs) {
  FrameRecord r;
  r.control.u_in_force = 0.25;
  r.control.intervals = 2;
  const std::string path = ::testing::TempDir() + "/rig_records_older.csv";
  {
    OutputFile f(path);
    WriteFramesCsvHeader(f);
    WriteFramesCsvRow(f, r);
    f.Close();
  }
  std::vector<std::string> lines = Lines(path);
  for (std::string& line : lines) {
    for (int k = 0; k < 2; ++k) line.erase(line.rfind(','));
  }
  WriteLines(path, lines);
  const std::vector<FrameRecord> read = ReadFramesCsv(path);
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].control.u_in_force, 0.0);
  EXPECT_EQ(read[0].control.intervals, 0);
}

TEST(RigRecords, AMalformedIntervalFieldNamesItsLineAndColumn) {
  FrameRecord r;
  r.control.intervals = 1;
  const std::string path = ::testing::TempDir() + "/rig_records_malformed.csv";
  for (const std::string field : {"0.5;x", "0.5;;0.5", "1;2;3;4;5;6;7;8;9"}) {
    SCOPED_TRACE(field);
    {
      OutputFile f(path);
      WriteFramesCsvHeader(f);
      WriteFramesCsvRow(f, r);
      WriteFramesCsvRow(f, r);
      f.Close();
    }
    std::vector<std::string> lines = Lines(path);
    const size_t start = lines[2].rfind(',') + 1;
    lines[2] = lines[2].substr(0, start) + field;
    WriteLines(path, lines);
    const size_t offset = field.size() > 10 ? 16 : 4;  // of the entry at fault
    try {
      ReadFramesCsv(path);
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      const std::string where = path + ":3:" + std::to_string(start + 1 + offset) + ": u_intervals";
      EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << e.what() << "\nexpected " << where;
    }
  }
}

}  // namespace
}  // namespace nmpc
