#pragma once
// The controller's side of the rig path, the one piece of code that both
// `testbench run` (virtual time) and nmpc-controller (wall clock, UDP) run:
//
//   frame in (seq, board time, counts, status) -> decode the counts into
//   p and theta -> dt from the board's timestamps -> loss from seq gaps ->
//   estimate and step (NmpcController) -> COMMAND out -> FrameRecord.
//
// It never sees the plant. Lifecycle: Connect (HELLO / BOARD_INFO, checked
// against the parameter file) -> Arm -> Run -> Stop (a zero COMMAND, then
// DISARM). In Run, handling a frame allocates nothing and does no I/O but
// the link's send and the sink's copy.
//
// Re-arming after a watchdog trip is the controller's policy, not the
// board's (the board never resumes by itself): with rearm_after_frames = N
// > 0 the loop sends ARM once it has received N consecutive frames (no seq
// gap) that report TRIPPED, and commands again from that frame on; with 0
// it never re-arms. While the board reports TRIPPED and no ARM is due, the
// loop still estimates and steps (so that the estimate stays current) but
// sends no COMMAND.
//
// An identification experiment (options.excitation, src/excitation.hpp)
// sends its open-loop input in place of the NMPC's command and steps no
// controller; everything else (the re-arm policy, the plausibility check,
// the records) is the same.
//
// Each COMMAND carries the plan's first controller.plan_inputs_sent inputs
// (the board's plan buffer rides out lost commands with them). The loop
// keeps the plans it sent, and gives the controller the inputs the board
// applied (AppliedInputs): for the delay compensation the one the frame
// reports in force (the COMMAND and the entry of its plan; zero while the
// board is TRIPPED or DISARMED or the plan has run out); for the
// estimator the mean over each sample interval since the previous frame,
// replayed by the board's rules from the plan in force at the previous
// frame's tick and the one this frame reports (ReplayIntervals).
//
// Each COMMAND goes out controller.command_copies times, the same datagram
// (the same seq and bytes): the first when the frame is handled, each
// further copy controller.command_copy_spacing_s after the one before,
// while the loop waits for the next frame (Run's wait ends at the copy's
// time, then at the silence deadline). A frame handled before a copy is
// due cancels the copies still to come: its answer supersedes them.
//
// Every frame's decoded measurement goes through the plausibility check
// (src/plausibility.hpp) first: when it fails, the loop sends a COMMAND of 0
// answering that frame, then DISARM, and from then on sends nothing and
// steps no more (it never re-arms); it keeps recording the frames, and
// stop() says why. measurement_nan events act here, on the decoded
// measurement, before the check and the controller see it.

#include <array>
#include <atomic>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

#include "controller/nmpc_controller.hpp"
#include "plant/encoder.hpp"
#include "src/device_link.hpp"
#include "src/excitation.hpp"
#include "src/loop_records.hpp"
#include "src/plausibility.hpp"
#include "src/scenario.hpp"

namespace nmpc {

// The board's BOARD_INFO disagrees with the parameter file or the
// configuration, or no board answered: the controller refuses to arm.
struct HandshakeError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Where handled frames go: a growing vector in virtual time, a preallocated
// ring in the real-time program.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  // Copies the record (or drops it, counted by the sink); never blocks.
  virtual void Push(const FrameRecord& record) = 0;
};

class VectorFrameSink final : public FrameSink {
 public:
  void Push(const FrameRecord& record) override { records.push_back(record); }
  std::vector<FrameRecord> records;
};

struct ControllerLoopOptions {
  // The controller's view of the encoders: counts per revolution and the
  // pulley radius of its parameter file, origin the pose at count 0 (the
  // scenario's initial_state: where the board powered up).
  EncoderPair decoders{QuadratureEncoder(4096), QuadratureEncoder(4096)};
  std::uint32_t sample_period_us = 25000;  // the configuration's Delta
  double duration_s = std::numeric_limits<double>::infinity();  // board time from the first frame
  double silence_timeout_s = 0.5;  // no frame for this long: the board is silent
  int rearm_after_frames = 0;      // 0: never (see above)
  // The run starts at the first frame that reports ARMED (the board's run
  // starts there too); frames before it only show the board is alive.
  // False for a run that never arms.
  bool start_when_armed = true;
  int hello_attempts = 5;
  double hello_timeout_s = 0.2;
  // Only set_point and measurement_nan events act here, at the first frame
  // whose board time (from the first frame) is at or after their t_s.
  std::vector<ScenarioEvent> events;
  PlausibilityLimits plausibility;
  // An identification experiment: the loop sends this input (run time from
  // the first frame) in place of the NMPC's command, and does not step the
  // controller (src/excitation.hpp).
  ExcitationConfig excitation;
};

// Why and when the loop stopped the motor.
struct LoopStop {
  PlausibilityVerdict verdict;  // reason kNone: it never did
  double t_s = 0.0;             // board time from the first frame
  std::uint32_t seq = 0;        // the frame that failed the check
};

// kMotorStopped: silent for silence_timeout_s after the plausibility check
// stopped the motor, the end the loop's DISARM asks for (rig-emulator ends
// its run there); kBoardSilent: silent at any other time.
enum class LoopEnd { kDuration, kStopRequested, kBoardSilent, kLinkClosed, kMotorStopped };
const char* ToString(LoopEnd end);

struct ControllerLoopCounters {
  std::uint64_t frames = 0;          // handled
  std::uint64_t frames_missed = 0;   // seq gaps
  std::uint64_t stale_frames = 0;    // seq not newer than the newest handled: dropped
  std::uint64_t other_messages = 0;  // BOARD_INFO outside the handshake
  std::uint64_t frames_before_start = 0;
  std::uint64_t commands = 0;
  std::uint64_t command_copies = 0;  // copies sent beyond each COMMAND's first
  std::uint64_t rearms = 0;
  std::uint64_t tripped_frames = 0;
  std::uint64_t non_finite_measurements = 0;  // frames whose decoded p or theta was not finite
  std::uint64_t stopped_frames = 0;           // frames handled after the plausibility stop (it included)
};

class ControllerLoop {
 public:
  ControllerLoop(NmpcController& controller, DeviceLink& link, const ControllerLoopOptions& options);

  // HELLO until a BOARD_INFO answers it; checks the protocol version, the
  // sample period and both encoders' counts per revolution. Throws
  // HandshakeError, naming both values, on a mismatch or when no board
  // answers. From the second attempt on each HELLO goes with a probe of the
  // previous version, so that a board of that version answers and is
  // refused by name.
  const wire::BoardInfo& Connect();
  void Arm();
  // Handles frames until the duration has passed, `stop` turns true, the
  // board is silent for silence_timeout_s, or the link closes.
  LoopEnd Run(FrameSink& sink, const std::atomic<bool>* stop = nullptr);
  // A COMMAND of 0 answering the last frame, then DISARM.
  void Stop();

  const ControllerLoopCounters& counters() const { return counters_; }
  const LoopStop& stop() const { return stop_; }
  const wire::BoardInfo& board_info() const { return info_; }
  // The PWM for a command u: round(u * full scale), within the board's
  // limit and within the largest PWM whose duty pwm / full scale is at most
  // the controller's u_max.
  std::int32_t ToPwm(double u) const;

 private:
  void HandleFrame(const wire::Message& message, FrameSink& sink);
  // measurement_nan: the decoded measurement as the controller gets it.
  void InjectMeasurementFaults(double t_run, FrameRecord& rec) const;
  // The frame that fails the plausibility check: a zero COMMAND, DISARM.
  void StopMotor(const wire::Message& message, double t_run, const PlausibilityVerdict& verdict, FrameRecord& rec);
  void SendMessage(const wire::Payload& payload);
  // The next copy of the last plan sent (SendPlan), due now.
  void SendCopy();
  // The COMMAND answering `frame_seq`: the plan's first K inputs (all of a
  // shorter horizon), u_0 the step's command; kept in sent_.
  void SendPlan(std::uint32_t frame_seq, FrameRecord& rec);
  // The input the frame reports in force, from the plan sent with that
  // COMMAND (the frame's PWM when the plan is no longer kept).
  double AppliedInput(const wire::SensorFrame& f) const;

  // The plans of the last kSentPlans COMMANDs, by seq modulo kSentPlans.
  struct SentPlan {
    std::uint32_t seq = 0;
    std::uint32_t answers = 0;  // a, the frame it answers
    std::uint32_t length = 0;
    std::array<double, wire::kMaxPlanInputs> u{};
  };
  // The kept plan of COMMAND `seq`; nullptr for 0 or one no longer kept.
  const SentPlan* KeptPlan(std::uint32_t seq) const;
  // The mean input on the motor over each sample interval from the
  // previous handled frame's tick k0 to this frame's tick k, by the
  // board's rules (docs/protocol.md, "The plan buffer"): from k0 the plan
  // in force then (as that frame reported it), moving to its later entries
  // at the ticks without an answer; when this frame reports a newer
  // COMMAND, that one from its arrival in the first interval (the only
  // COMMANDs sent since k0 answer k0 or earlier frames), delay_compensation_s
  // after tick k0, at its entry for that time; when it reports none, the
  // plan of k0 until the tick its watchdog trips (T_wd after its arrival),
  // at the latest tick k, and 0 after. End switches closed at k0 hold the
  // motor as the board does. `now` is the input this frame reports.
  AppliedInputs ReplayIntervals(const wire::SensorFrame& f, std::uint32_t seq, double now) const;

  static constexpr std::size_t kSentPlans = 64;
  std::array<SentPlan, kSentPlans> sent_{};
  double applied_last_ = 0.0;  // the input in force at the last handled frame
  // The last handled frame's report: the COMMAND in force, its plan's
  // entry, and the status bits (end switches).
  std::uint32_t last_command_seq_ = 0;
  std::uint32_t last_plan_index_ = 0;
  std::uint32_t last_status_ = 0;
  std::uint32_t last_answer_seq_ = 0;  // the COMMAND answering that frame; 0: none sent
  // The copies of the last plan still to send, and when the next is due on
  // the link's clock.
  wire::Message copy_;
  int copies_left_ = 0;
  double copy_due_s_ = 0.0;

  NmpcController& controller_;
  DeviceLink& link_;
  ControllerLoopOptions options_;
  bool open_loop_;  // an experiment's run: options_.excitation has a signal
  std::vector<ScenarioEvent> set_points_;  // sorted by t_s
  std::vector<ScenarioEvent> bad_measurements_;  // measurement_nan
  PlausibilityCheck plausibility_;
  LoopStop stop_;
  bool stopped_ = false;
  size_t next_set_point_ = 0;
  double set_point_ = 0.0;
  wire::BoardInfo info_;
  std::uint32_t next_seq_ = 1;  // the controller's counter (docs/protocol.md)
  bool have_frame_ = false;
  std::uint32_t last_frame_seq_ = 0;
  std::uint64_t last_board_time_us_ = 0;
  std::uint64_t first_board_time_us_ = 0;
  int tripped_run_ = 0;  // consecutive in-sequence frames reporting TRIPPED
  FrameRecord record_;   // filled in place, then pushed
  ControllerLoopCounters counters_;
};

}  // namespace nmpc
