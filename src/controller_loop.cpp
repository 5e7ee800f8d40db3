#include "src/controller_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "plant/contract.hpp"

namespace nmpc {
namespace {

double WallSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

const char* ToString(LoopEnd end) {
  switch (end) {
    case LoopEnd::kDuration: return "duration";
    case LoopEnd::kStopRequested: return "stop_requested";
    case LoopEnd::kBoardSilent: return "board_silent";
    case LoopEnd::kLinkClosed: return "link_closed";
    case LoopEnd::kMotorStopped: return "motor_stopped";
  }
  return "unknown";
}

namespace {
const ControllerLoopOptions& Checked(const ControllerLoopOptions& o) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  // The duration and the silence timeout may be infinite (run until
  // stopped; a virtual-time board is never silent).
  NMPC_DEMAND(o.sample_period_us >= 1 && o.duration_s > 0.0 && o.silence_timeout_s > 0.0 &&
                  o.rearm_after_frames >= 0 && o.hello_attempts >= 1 && positive(o.hello_timeout_s),
              "ControllerLoop: sample period {} us (>= 1), duration {} s and silence timeout {} s (> 0), HELLO "
              "timeout {} s (finite, > 0), re-arm after {} frames (>= 0), {} HELLO attempts (>= 1)",
              o.sample_period_us, o.duration_s, o.silence_timeout_s, o.hello_timeout_s, o.rearm_after_frames,
              o.hello_attempts);
  const PlausibilityLimits& l = o.plausibility;
  NMPC_DEMAND(!l.enabled || (l.max_abs_p_m > 0.0 && l.max_speed_m_per_s > 0.0 &&
                             l.max_angular_speed_rad_per_s > 0.0 && l.max_non_finite_s >= 0.0),
              "ControllerLoop: plausibility limits {} m, {} m/s, {} rad/s (> 0) and {} s (>= 0)", l.max_abs_p_m,
              l.max_speed_m_per_s, l.max_angular_speed_rad_per_s, l.max_non_finite_s);
  return o;
}
}  // namespace

ControllerLoop::ControllerLoop(NmpcController& controller, DeviceLink& link, const ControllerLoopOptions& options)
    : controller_(controller),
      link_(link),
      options_(Checked(options)),
      open_loop_(IsOpenLoop(options_.excitation)),
      plausibility_(options.plausibility) {
  for (const ScenarioEvent& e : options_.events) {
    if (e.kind == ScenarioEvent::Kind::kSetPoint) set_points_.push_back(e);
    if (e.kind == ScenarioEvent::Kind::kMeasurementNan) bad_measurements_.push_back(e);
  }
  std::stable_sort(set_points_.begin(), set_points_.end(),
                   [](const ScenarioEvent& a, const ScenarioEvent& b) { return a.t_s < b.t_s; });
  const size_t points = static_cast<size_t>(controller_.config().horizon) + 1;
  record_.predicted_p.assign(points, 0.0);
  record_.predicted_theta.assign(points, 0.0);
}

void ControllerLoop::SendMessage(const wire::Payload& payload) {
  link_.Send(wire::Message{next_seq_++, payload});
}

const wire::BoardInfo& ControllerLoop::Connect() {
  static_assert(kMaxPlanInputsSent == static_cast<int>(wire::kMaxPlanInputs));
  for (int attempt = 0; attempt < options_.hello_attempts; ++attempt) {
    const std::uint32_t hello_seq = next_seq_;
    SendMessage(wire::Hello{wire::kVersion, options_.sample_period_us});
    // A board of the previous version drops this version's HELLO unread:
    // the probe makes it answer in its own.
    if (attempt > 0) link_.SendVersionProbe(next_seq_++, options_.sample_period_us);
    const double deadline = link_.Now() + options_.hello_timeout_s;
    wire::Message m;
    for (;;) {
      const ReceiveResult r = link_.Receive(m, deadline);
      if (const std::uint8_t v = link_.foreign_version(); v != 0) {
        throw HandshakeError(fmt::format(
            "refusing to arm: the board speaks protocol version {}, this controller version {}", v, wire::kVersion));
      }
      if (r == ReceiveResult::kClosed) throw HandshakeError("the link closed before the board answered HELLO");
      if (r == ReceiveResult::kTimeout) break;
      const auto* info = std::get_if<wire::BoardInfo>(&m.payload);
      if (info == nullptr || m.seq != hello_seq) continue;  // frames may flow already; an old answer
      const wire::BoardInfo& b = *info;
      const auto refuse = [](const std::string& what) {
        throw HandshakeError("refusing to arm: " + what);
      };
      if (b.sample_period_us != options_.sample_period_us) {
        refuse(fmt::format("the board's sample period is {} us, the configuration's controller.sample_s is {} us",
                           b.sample_period_us, options_.sample_period_us));
      }
      const auto cart = static_cast<std::uint32_t>(options_.decoders.cart.counts_per_rev());
      const auto pendulum = static_cast<std::uint32_t>(options_.decoders.pendulum.counts_per_rev());
      if (b.cart_counts_per_rev != cart) {
        refuse(fmt::format("the board's cart encoder has {} counts per revolution, the parameter file's "
                           "encoders.cart_counts_per_rev is {}",
                           b.cart_counts_per_rev, cart));
      }
      if (b.pendulum_counts_per_rev != pendulum) {
        refuse(fmt::format("the board's pendulum encoder has {} counts per revolution, the parameter file's "
                           "encoders.pendulum_counts_per_rev is {}",
                           b.pendulum_counts_per_rev, pendulum));
      }
      info_ = b;
      return info_;
    }
  }
  throw HandshakeError(fmt::format(
      "no BOARD_INFO after {} HELLOs ({} s apart): no board at that address, or one that does not speak "
      "protocol version {}",
      options_.hello_attempts, options_.hello_timeout_s, wire::kVersion));
}

void ControllerLoop::Arm() { SendMessage(wire::Arm{}); }

std::int32_t ControllerLoop::ToPwm(double u) const {
  const double full_scale = info_.pwm_full_scale;
  // The largest PWM whose duty is within u_max: rounding u_max * full scale
  // to the nearest would step past u_max whenever it is not a whole number
  // (0.5 * 32767 = 16383.5 -> 16384, a duty of 0.500015).
  double bound = std::floor(controller_.config().u_max * full_scale);
  if (bound / full_scale > controller_.config().u_max) bound -= 1.0;
  const double limit = std::min<double>(info_.pwm_limit, bound);
  const double pwm = std::clamp(static_cast<double>(std::lround(u * full_scale)), -limit, limit);
  return static_cast<std::int32_t>(pwm);
}

LoopEnd ControllerLoop::Run(FrameSink& sink, const std::atomic<bool>* stop) {
  double deadline = link_.Now() + options_.silence_timeout_s;
  const auto duration_us = static_cast<double>(options_.duration_s) * 1e6;
  wire::Message m;
  for (;;) {
    if (stop != nullptr && stop->load(std::memory_order_relaxed)) return LoopEnd::kStopRequested;
    // A copy due before the silence deadline ends the wait first.
    const bool copy_first = copies_left_ > 0 && copy_due_s_ < deadline;
    const ReceiveResult r = link_.Receive(m, copy_first ? copy_due_s_ : deadline);
    if (r == ReceiveResult::kClosed) return LoopEnd::kLinkClosed;
    if (r == ReceiveResult::kTimeout && copy_first) {
      if (stop != nullptr && stop->load(std::memory_order_relaxed)) return LoopEnd::kStopRequested;
      SendCopy();
      continue;
    }
    if (r == ReceiveResult::kTimeout) {
      // A stop request wakes the wait through the deadline check above.
      if (stop != nullptr && stop->load(std::memory_order_relaxed)) return LoopEnd::kStopRequested;
      return stop_.verdict.reason != StopReason::kNone ? LoopEnd::kMotorStopped : LoopEnd::kBoardSilent;
    }
    if (!std::holds_alternative<wire::SensorFrame>(m.payload)) {
      ++counters_.other_messages;
      continue;
    }
    if (have_frame_ && m.seq <= last_frame_seq_) {
      ++counters_.stale_frames;
      continue;
    }
    const auto& f = std::get<wire::SensorFrame>(m.payload);
    if (!have_frame_ && options_.start_when_armed && (f.status & wire::kStatusArmed) == 0) {
      ++counters_.frames_before_start;
      deadline = link_.Now() + options_.silence_timeout_s;
      continue;
    }
    if (have_frame_ && static_cast<double>(f.board_time_us - first_board_time_us_) >= duration_us) {
      return LoopEnd::kDuration;
    }
    HandleFrame(m, sink);
    deadline = link_.Now() + options_.silence_timeout_s;
  }
}

void ControllerLoop::HandleFrame(const wire::Message& message, FrameSink& sink) {
  const double wall_in = WallSeconds();
  const auto& f = std::get<wire::SensorFrame>(message.payload);
  copies_left_ = 0;  // this frame's answer supersedes the last one's copies
  FrameRecord& rec = record_;
  rec.seq = message.seq;
  rec.board_time_us = f.board_time_us;
  rec.cart_count = f.cart_count;
  rec.pendulum_count = f.pendulum_count;
  rec.status = f.status;
  rec.pwm_reported = f.pwm_applied;
  rec.applied_sensor_seq = f.applied_sensor_seq;
  rec.plan_index = f.plan_index;
  rec.board_commands_ignored = f.commands_ignored;
  rec.board_packets_rejected = f.packets_rejected;
  rec.received_s = link_.Now();
  // Loss from the seq gap, dt from the board's clock: no oracle.
  rec.frames_missed = have_frame_ ? message.seq - last_frame_seq_ - 1 : 0;
  rec.dt_s = have_frame_ ? static_cast<double>(f.board_time_us - last_board_time_us_) / 1e6 : 0.0;
  if (!have_frame_) first_board_time_us_ = f.board_time_us;
  counters_.frames_missed += rec.frames_missed;
  ++counters_.frames;

  const double t_run = static_cast<double>(f.board_time_us - first_board_time_us_) / 1e6;
  while (next_set_point_ < set_points_.size() && set_points_[next_set_point_].t_s <= t_run + 1e-12) {
    set_point_ = set_points_[next_set_point_++].p_m;
    controller_.set_set_point(set_point_);
  }
  rec.set_point_m = set_point_;
  rec.p_measured = options_.decoders.cart.Decode(f.cart_count);
  rec.theta_measured = options_.decoders.pendulum.Decode(f.pendulum_count);
  InjectMeasurementFaults(t_run, rec);
  if (!std::isfinite(rec.p_measured) || !std::isfinite(rec.theta_measured)) ++counters_.non_finite_measurements;

  // The re-arm policy (see the header).
  const bool tripped = (f.status & wire::kStatusTripped) != 0;
  if (tripped) {
    ++counters_.tripped_frames;
    tripped_run_ = (rec.frames_missed == 0 && tripped_run_ > 0) ? tripped_run_ + 1 : 1;
  } else {
    tripped_run_ = 0;
  }

  // The plausibility check: a failure stops the motor for good.
  rec.stop = PlausibilityVerdict{};
  if (!stopped_) {
    const PlausibilityVerdict verdict = plausibility_.Check(rec.p_measured, rec.theta_measured, f.board_time_us);
    if (verdict.reason != StopReason::kNone) StopMotor(message, t_run, verdict, rec);
  }
  rec.stopped = stopped_;
  if (stopped_) {
    ++counters_.stopped_frames;
    rec.rearmed = false;
    rec.control = ControlRecord{};
    rec.cost_eval_time_s = 0.0;
    rec.predicted_p.clear();  // keeps its capacity: no allocation
    rec.predicted_theta.clear();
    if (rec.stop.reason == StopReason::kNone) {
      rec.command_sent = false;
      rec.pwm = 0;
      rec.command_seq = 0;
    }
    rec.latency_s = WallSeconds() - wall_in;
    have_frame_ = true;
    last_frame_seq_ = message.seq;
    last_board_time_us_ = f.board_time_us;
    sink.Push(rec);
    return;
  }

  rec.rearmed = tripped && options_.rearm_after_frames > 0 && tripped_run_ >= options_.rearm_after_frames;
  if (rec.rearmed) {
    Arm();
    ++counters_.rearms;
    tripped_run_ = 0;
  }

  // The inputs the board applied, as the frames report them.
  const double applied_now = AppliedInput(f);
  rec.open_loop = open_loop_;
  if (rec.open_loop) {
    // The experiment's input; a non-finite p (measurement_nan) gets no pull.
    rec.control = ControlRecord{};
    rec.control.u_in_force = applied_now;
    const double u_max = controller_.config().u_max;
    rec.control.u = std::clamp(ExcitationCommand(options_.excitation, t_run,
                                                 std::isfinite(rec.p_measured) ? rec.p_measured : 0.0),
                               -u_max, u_max);
    rec.control.estimate << rec.p_measured, rec.theta_measured, 0.0, 0.0;
    rec.predicted_p.clear();  // keeps its capacity: no allocation
    rec.predicted_theta.clear();
    rec.cost_eval_time_s = 0.0;
  } else {
    rec.control = controller_.Step(rec.p_measured, rec.theta_measured, rec.dt_s,
                                   ReplayIntervals(f, message.seq, applied_now));
    const Trajectory& pred = controller_.predicted();
    rec.predicted_p.resize(static_cast<size_t>(pred.cols()));
    rec.predicted_theta.resize(static_cast<size_t>(pred.cols()));
    for (Eigen::Index i = 0; i < pred.cols(); ++i) {
      rec.predicted_p[static_cast<size_t>(i)] = pred(kP, i);
      rec.predicted_theta[static_cast<size_t>(i)] = pred(kTheta, i);
    }
    const int evals = controller_.sqp().cost_evals();
    rec.cost_eval_time_s = evals > 0 ? controller_.sqp().cost_eval_time_s() / evals : 0.0;
  }
  applied_last_ = applied_now;
  last_command_seq_ = f.applied_command_seq;
  last_plan_index_ = f.plan_index;
  last_status_ = f.status;

  rec.command_sent = !tripped || rec.rearmed;
  rec.pwm = 0;
  rec.command_seq = 0;
  if (rec.command_sent) {
    SendPlan(message.seq, rec);
    ++counters_.commands;
  }
  last_answer_seq_ = rec.command_seq;
  rec.latency_s = WallSeconds() - wall_in;
  have_frame_ = true;
  last_frame_seq_ = message.seq;
  last_board_time_us_ = f.board_time_us;
  sink.Push(rec);
}

void ControllerLoop::SendPlan(std::uint32_t frame_seq, FrameRecord& rec) {
  // An experiment's input is one sample's: a plan of one, so that a lost
  // command is never made up from the idle NMPC's plan.
  const int k = rec.open_loop ? 1 : std::min(controller_.config().plan_inputs_sent, controller_.config().horizon);
  const double u_max = controller_.config().u_max;
  const Eigen::VectorXd& plan = controller_.plan();
  wire::Command c;
  c.answers_sensor_seq = frame_seq;
  c.plan_length = static_cast<std::uint32_t>(k);
  SentPlan& kept = sent_[next_seq_ % kSentPlans];
  kept.seq = next_seq_;
  kept.answers = frame_seq;
  kept.length = c.plan_length;
  for (int i = 0; i < k; ++i) {
    // u_0 is the step's bounded command; the later inputs bounded alike.
    const double p = i == 0 ? rec.control.u : plan[i];
    const double u = std::isfinite(p) ? std::clamp(p, -u_max, u_max) : 0.0;
    kept.u[static_cast<size_t>(i)] = u;
    c.pwm[static_cast<size_t>(i)] = ToPwm(u);
  }
  rec.pwm = c.pwm[0];
  rec.command_seq = next_seq_;
  copy_ = wire::Message{next_seq_, c};
  SendMessage(c);
  copies_left_ = controller_.config().command_copies - 1;
  copy_due_s_ = link_.Now() + controller_.config().command_copy_spacing_s;
}

void ControllerLoop::SendCopy() {
  link_.Send(copy_);
  ++counters_.command_copies;
  --copies_left_;
  copy_due_s_ += controller_.config().command_copy_spacing_s;
}

const ControllerLoop::SentPlan* ControllerLoop::KeptPlan(std::uint32_t seq) const {
  if (seq == 0) return nullptr;
  const SentPlan& kept = sent_[seq % kSentPlans];
  return kept.seq == seq ? &kept : nullptr;
}

AppliedInputs ControllerLoop::ReplayIntervals(const wire::SensorFrame& f, std::uint32_t seq, double now) const {
  const NmpcConfig& config = controller_.config();
  AppliedInputs in;
  in.now = now;
  if (!have_frame_) {
    in.interval[0] = MeanInputOverInterval(config, 0.0, now);
    return in;
  }
  const std::uint32_t k0 = last_frame_seq_;
  const int intervals = static_cast<int>(std::min<std::uint32_t>(seq - k0, kEkfMaxSamplesPredicted));
  in.intervals = intervals;
  const SentPlan* held = KeptPlan(last_command_seq_);
  const bool reports_newer = f.applied_command_seq != 0 && f.applied_command_seq != last_command_seq_;
  const SentPlan* newer = reports_newer ? KeptPlan(f.applied_command_seq) : nullptr;
  if ((last_command_seq_ != 0 && held == nullptr) || (reports_newer && newer == nullptr)) {
    // A plan no longer kept: the two reports are all there is.
    for (int s = 0; s < intervals; ++s) {
      in.interval[static_cast<size_t>(s)] = MeanInputOverInterval(config, applied_last_, now);
    }
    return in;
  }
  // What arrives in the first interval, whether it finds the watchdog
  // passed (the board trips then), and the first tick with no plan.
  const SentPlan* arriving = newer;
  bool trips_on_arrival = false;
  std::int64_t cut = std::numeric_limits<std::int64_t>::max();
  if (f.applied_command_seq == 0 && held != nullptr) {
    // Dropped: by the watchdog, T_wd after the arrival of the plan in force
    // (delay_compensation_s after the tick it answers). The answer to k0,
    // when one was sent, either found it passed, or was applied and ran
    // into its own watchdog by tick `seq`, or was lost.
    const auto period = static_cast<std::int64_t>(info_.sample_period_us);
    const auto watchdog = static_cast<std::int64_t>(info_.watchdog_us);
    const std::int64_t delay = std::llround(config.delay_compensation_s * 1e6);
    const std::int64_t trip_after = (watchdog + delay + period - 1) / period;  // ticks after the answered one
    const SentPlan* answer = KeptPlan(last_answer_seq_);
    if (answer != nullptr && answer->answers == k0 &&
        static_cast<std::int64_t>(k0 - held->answers) * period >= watchdog) {
      trips_on_arrival = true;
    } else if (answer != nullptr && answer->answers == k0 &&
               static_cast<std::int64_t>(k0) + trip_after <= static_cast<std::int64_t>(seq)) {
      arriving = answer;
      cut = static_cast<std::int64_t>(k0) + trip_after;
    } else {
      cut = std::clamp<std::int64_t>(static_cast<std::int64_t>(held->answers) + trip_after,
                                     static_cast<std::int64_t>(k0) + 1, static_cast<std::int64_t>(seq));
    }
  }
  // The plan's entry the motor gets, the end switches of k0 holding it.
  const auto input = [this](const SentPlan* plan, std::uint32_t index) {
    if (plan == nullptr || index >= plan->length) return 0.0;
    const double u = plan->u[index];
    if ((last_status_ & wire::kStatusLeftEndSwitch) != 0 && u < 0.0) return 0.0;
    if ((last_status_ & wire::kStatusRightEndSwitch) != 0 && u > 0.0) return 0.0;
    return u;
  };
  // The board at tick j: entry j - a once no answer to frame j - 1 has come.
  const auto step = [](const SentPlan* plan, std::uint32_t index, std::uint32_t j) {
    if (plan == nullptr) return index;
    const std::int64_t i = static_cast<std::int64_t>(j) - static_cast<std::int64_t>(plan->answers);
    if (i < 2 || i <= static_cast<std::int64_t>(index)) return index;
    return static_cast<std::uint32_t>(std::min<std::int64_t>(i, plan->length));
  };
  const SentPlan* plan = held;
  std::uint32_t index = last_plan_index_;
  double opening = applied_last_;  // the input at tick k0 as its frame reported it
  for (int s = 0; s < intervals; ++s) {
    const std::uint32_t j = k0 + static_cast<std::uint32_t>(s);  // the interval's opening tick
    if (s > 0) {
      if (static_cast<std::int64_t>(j) >= cut) plan = nullptr;
      index = step(plan, index, j);
      opening = input(plan, index);
    }
    double after = opening;
    if (s == 0 && trips_on_arrival) {
      plan = nullptr;
      after = 0.0;
    } else if (s == 0 && arriving != nullptr) {
      // Its entry for the arrival after tick k0 (a late answer starts later).
      plan = arriving;
      index = static_cast<std::uint32_t>(std::min<std::int64_t>(
          std::max<std::int64_t>(static_cast<std::int64_t>(k0) - static_cast<std::int64_t>(plan->answers), 0),
          plan->length));
      after = input(plan, index);
    }
    in.interval[static_cast<size_t>(s)] = MeanInputOverInterval(config, opening, after);
  }
  return in;
}

double ControllerLoop::AppliedInput(const wire::SensorFrame& f) const {
  if (f.applied_command_seq == 0 || (f.status & wire::kStatusArmed) == 0) return 0.0;
  // A closed end switch holds the motor at zero whatever the plan says.
  if (f.pwm_applied == 0 && (f.status & (wire::kStatusLeftEndSwitch | wire::kStatusRightEndSwitch)) != 0) return 0.0;
  const SentPlan& kept = sent_[f.applied_command_seq % kSentPlans];
  if (kept.seq != f.applied_command_seq) return static_cast<double>(f.pwm_applied) / info_.pwm_full_scale;
  return f.plan_index < kept.length ? kept.u[f.plan_index] : 0.0;
}

void ControllerLoop::InjectMeasurementFaults(double t_run, FrameRecord& rec) const {
  using M = ScenarioEvent::Measurement;
  using V = ScenarioEvent::BadValue;
  for (const ScenarioEvent& e : bad_measurements_) {
    if (!e.Covers(t_run)) continue;
    const double bad = e.value == V::kNan        ? std::numeric_limits<double>::quiet_NaN()
                       : e.value == V::kPlusInf ? std::numeric_limits<double>::infinity()
                                                : -std::numeric_limits<double>::infinity();
    if (e.measurement != M::kPendulum) rec.p_measured = bad;
    if (e.measurement != M::kCart) rec.theta_measured = bad;
  }
}

void ControllerLoop::StopMotor(const wire::Message& message, double t_run, const PlausibilityVerdict& verdict,
                               FrameRecord& rec) {
  stopped_ = true;
  stop_ = LoopStop{verdict, t_run, message.seq};
  rec.stop = verdict;
  rec.command_sent = true;
  rec.pwm = 0;
  rec.command_seq = next_seq_;
  SendMessage(wire::SingleCommand(message.seq, 0));
  ++counters_.commands;
  SendMessage(wire::Disarm{});
}

void ControllerLoop::Stop() {
  copies_left_ = 0;
  if (have_frame_) SendMessage(wire::SingleCommand(last_frame_seq_, 0));
  SendMessage(wire::Disarm{});
}

}  // namespace nmpc
