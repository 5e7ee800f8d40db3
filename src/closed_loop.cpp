#include "src/closed_loop.hpp"

#include <cmath>

#include "src/controller_loop.hpp"
#include "src/simulated_board.hpp"

namespace nmpc {

std::vector<LoopSample> RunClosedLoop(Plant& plant, EncoderPair& encoders,
                                      NmpcController& controller, const LoopOptions& options,
                                      const ProgressFn& progress, BoardCounters* board_counters) {
  const double sample_s = controller.config().sample_s;
  SimulatedBoard board(plant, encoders, sample_s, options, progress);
  ControllerLoopOptions lo;
  lo.decoders = encoders;
  lo.sample_period_us = static_cast<std::uint32_t>(std::llround(sample_s * 1e6));
  // In virtual time the board is never silent: the run ends when the link closes.
  lo.silence_timeout_s = std::numeric_limits<double>::infinity();
  lo.rearm_after_frames = options.rearm_after_frames;
  lo.events = options.events;
  lo.plausibility = options.plausibility;
  lo.excitation = options.excitation;
  // With a fixed compute delay the run is bit-reproducible, so the step's
  // deadline (controller.step_deadline_s) is read on the modelled clock:
  // the work done at fixed costs, the same on every machine. A measured
  // delay is the wall time, and so is the deadline's clock then.
  ModelledStepClock modelled;
  StepClock* const caller_clock = controller.step_clock();
  if (options.delay_mode == DelayMode::kFixed) controller.set_step_clock(&modelled);
  ControllerLoop loop(controller, board, lo);
  loop.Connect();
  loop.Arm();
  VectorFrameSink sink;
  sink.records.reserve(static_cast<size_t>(std::floor(options.duration_s / sample_s + 1e-9)) + 1);
  loop.Run(sink);
  loop.Stop();
  if (board_counters != nullptr) *board_counters = board.board().counters();
  controller.set_step_clock(caller_clock);
  return MergeRecords(board.truth(), sink.records, options.events);
}

}  // namespace nmpc
