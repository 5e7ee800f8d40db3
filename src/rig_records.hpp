#pragma once
// The records of a run over UDP as files, and what the controller alone can
// say about a run. nmpc-controller streams its FrameRecords to frames.csv;
// rig-emulator writes its TruthRecords to truth.csv; `testbench run` with
// link.transport: udp reads both back and joins them (MergeRecords) into the
// same run folder as a virtual-time run. Numbers round-trip (17 digits).
// Formats: docs/run-folder.md.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "src/loop_records.hpp"
#include "src/output_file.hpp"

namespace nmpc {

// The writers throw WriteError (src/output_file.hpp) when the file cannot
// be written.
void WriteFramesCsvHeader(OutputFile& f);
void WriteFramesCsvRow(OutputFile& f, const FrameRecord& r);
// The predicted horizon is not in frames.csv (horizon.csv has it).
// Throws InputError naming the file and line when it cannot be read.
std::vector<FrameRecord> ReadFramesCsv(const std::string& path);

// Writes the rows; the caller closes `f` (or commits its StagedFile).
void WriteTruthCsv(OutputFile& f, const std::vector<TruthRecord>& truth, const std::vector<double>& tick_late_s);
std::vector<TruthRecord> ReadTruthCsv(const std::string& path);

// A run without a plant (the real rig): each handled frame's row holds
// what the controller knows, its measurement and estimate for the state and
// the frame's reported PWM for u_applied; rows for the seq gaps between
// them are lost frames. Run time 0 at the first frame.
std::vector<TruthRecord> TruthFromFrames(const std::vector<FrameRecord>& frames, double sample_s,
                                         std::uint32_t pwm_full_scale);

// The deadline monitor's figures from the controller's records:
// frame-to-command latency (wall clock), the period between frames'
// arrivals and its deviation from Delta (jitter), and misses: frames whose
// command the next frame reports as not yet applied (applied_sensor_seq),
// and commands that left more than Delta after their frame.
struct DeadlineStats {
  std::vector<double> latency_s, period_s;
  int late_commands = 0;      // the board's report
  int slow_commands = 0;      // latency over Delta
  nlohmann::json ToJson(double sample_s) const;
};
DeadlineStats ComputeDeadlineStats(const std::vector<FrameRecord>& frames, double sample_s);
// deadline.csv: one row a handled frame (seq, arrival, period, latency,
// late), for the histogram in deadline.png.
void WriteDeadlineCsv(const std::string& path, const std::vector<FrameRecord>& frames, double sample_s);

// Percentile of `v` (linear between order statistics), 0 when empty.
double Percentile(std::vector<double> v, double q);

}  // namespace nmpc
