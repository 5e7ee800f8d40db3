#pragma once
// Everything that defines the NMPC problem and its solver budget. The sizes,
// weights and limits are the paper's: N = 60, Delta = 25 ms, Q = diag(1, 10,
// 1e-4, 1e-4), R = 0.1, |u| <= 0.5, |p| <= 0.7 (soft), at most 4 SQP
// iterations; the formulation is this project's (periodic theta term,
// energy term, LQR guess, EKF), and Profile::kPaper gives the paper's.

#include <array>
#include <string>

namespace nmpc {

// How a step's SQP is started from the previous plan. kShift is the paper's:
// the inputs shifted by the samples elapsed, the last one repeated. kFeedback
// shifts them too but rolls them out from the new estimate with the
// time-varying LQR gains of the last linearisation, u_k = u*_{k+s} +
// K_{k+s} (x_k - x*_{k+s}): the system is unstable (time constant ~0.15 s
// against a 1.5 s horizon), so an open-loop shift turns an estimate error of
// a millirad into a predicted fall at the horizon's end, and the SQP starts
// far from the answer every sample. The feedback is used only while the last
// plan stays within feedback_angle_rad of upright (balancing); a swing-up
// keeps the plain shift.
enum class WarmStart { kShift, kFeedback };

// The stage cost's theta term. kQuadratic is the paper's q_theta theta^2 on
// the wrapped angle. kPeriodic is q_theta 2 (1 - cos theta), the square of
// the residual 2 sin(theta / 2): equal to theta^2 near upright to fourth
// order, smooth and 2 pi-periodic, so that hanging is a maximum of the term
// and neither swing direction is preferred (the quadratic term's gradient
// flips sign where the wrapped angle passes pi).
enum class ThetaCost { kQuadratic, kPeriodic };

// What is added to the last stage's cost. kNone is the paper's. kLqr adds
// phi(x_N)^T (P - Q) phi(x_N), with P the upright LQR's Riccati matrix for
// the same Q and R and phi the stage residual (terminal_cost.hpp), so that
// the horizon ends with the infinite-horizon cost-to-go of balancing.
enum class TerminalCost { kNone, kLqr };

// A named formulation. kDefault is this project's (the periodic theta term,
// the energy term, the LQR guess, the EKF; docs/controller.md,
// "Robustness"); kPaper is the paper's (quadratic theta, no energy term,
// one SQP from the warm start, the finite differences), which reproduces
// its logs to the bit.
enum class Profile { kDefault, kPaper };

// What the position rows bound. kPosition is the paper's: |p_k| <= p_max + s.
// kStoppingPoint bounds where the cart would come to rest braking at a_b,
// |p_k + v_k |v_k| / (2 a_b)| <= p_max + s, with a_b = braking_fraction
// times the model's acceleration of the whole rig at full drive, u_max
// F / M (k1 a1 u_max / b in the lumped constants): a cart that may brake
// less than the model says (a weaker drive, less friction) is kept far
// enough from the bound that its true braking still stops it there. The
// rows keep their number and their paired structure (paired_rows.hpp); the
// bounded quantity is C^1 in the state.
enum class PositionBound { kPosition, kStoppingPoint };

// Where the NMPC's x_0 comes from. kEkf, the default, is an extended Kalman
// filter on the Euler model with an input-disturbance state, whose
// estimate the plan compensates (ekf_estimator.hpp, docs/controller.md
// "Estimation"). kFiniteDifference is the paper's (19)
// (state_estimator.hpp), which Profile::kPaper sets.
enum class Estimator { kFiniteDifference, kEkf };

// The EKF's noise model and limits. Measurement standard deviations are
// per sample; the process noises are random walks, standard deviations
// per square root of a second (their variance grows by std^2 Delta a
// sample).
struct EkfSettings {
  double position_std_m = 5e-5;      // ~1 count of the cart encoder (4.6e-5 m)
  double angle_std_rad = 1.5e-3;     // ~1 count of the pendulum encoder (1.53e-3 rad)
  double velocity_noise = 0.5;       // m/s per sqrt(s): what the model misses of the cart's acceleration
  double angular_velocity_noise = 2.0;  // rad/s per sqrt(s)
  double bias_noise = 0.02;          // PWM per sqrt(s): how fast the input disturbance may drift
  double bias_max = 0.15;            // PWM: the estimate is kept within +-bias_max
};

// The most plan inputs a command carries (wire::kMaxPlanInputs).
inline constexpr int kMaxPlanInputsSent = 16;
// The most times a COMMAND is sent (NmpcConfig::command_copies).
inline constexpr int kMaxCommandCopies = 8;

struct NmpcConfig {
  int horizon = 60;            // N
  double sample_s = 0.025;     // Delta
  int euler_substeps = 10;     // M: delta = Delta / M = 2.5 ms
  std::array<double, 4> q = {1.0, 10.0, 1e-4, 1e-4};  // diag(Q) on [p, theta, v, omega]
  double r = 0.1;              // R
  double u_max = 0.5;          // |u| <= u_max (PWM)
  double p_max = 0.7;          // |p| <= p_max + s (m)
  PositionBound position_bound = PositionBound::kStoppingPoint;
  // a_b over the model's full-drive acceleration, with kStoppingPoint.
  double braking_fraction = 0.85;
  // Exact penalty on the slack: slack_l1 * s + slack_l2 * s^2. The linear
  // weight exceeds any multiplier the position constraints reach, so the
  // slack stays zero whenever the hard constraint can be met; the small
  // quadratic keeps the QP Hessian positive definite (Goldfarb-Idnani needs it).
  double slack_l1 = 1.0e5;
  double slack_l2 = 1.0e3;
  // Known delay from sampling to the command reaching the motor (uplink +
  // compute + downlink). The NMPC plans from the estimate predicted this far
  // ahead under the previous command; 0 plans from the sample itself, as
  // the paper does.
  double delay_compensation_s = 0.0;
  // K, the plan's inputs u_0..u_{K-1} each command carries: the board
  // applies them while commands are lost (docs/protocol.md, "The plan
  // buffer"). 1 sends the first input only. At most kMaxPlanInputsSent; a
  // shorter horizon sends all of its inputs.
  int plan_inputs_sent = 8;
  // Each COMMAND goes out command_copies times: the copies are the same
  // datagram (same seq, same bytes), sent command_copy_spacing_s apart
  // while the controller waits for the next frame; the board applies the
  // first to arrive and ignores the rest (docs/protocol.md, "Copies of a
  // COMMAND"). 1 sends each once. A frame that arrives before a copy is
  // due cancels the copies still to come, so copies spread past the
  // sample are fewer copies, not late ones.
  int command_copies = 2;
  double command_copy_spacing_s = 0.002;
  WarmStart warm_start = WarmStart::kFeedback;
  double feedback_angle_rad = 0.6;
  int max_sqp_iterations = 4;   // 1 = real-time iteration; large = until converged
  double kkt_tolerance = 1e-6;  // early exit once the scaled KKT residual is below this
  int max_qp_iterations = 400;  // active-set changes per QP
  int max_line_search_steps = 20;
  double armijo_c1 = 1e-4;
  // The step's hard deadline in seconds from its start (0: none), read on
  // the clock the caller injects (NmpcController::set_step_clock): no SQP
  // iteration is begun that the longest one so far would carry past it,
  // and at the deadline the running QP or line search is abandoned for the
  // best plan the step has (docs/controller.md, "The step's deadline").
  double step_deadline_s = 0.0;
  // A second SQP each step, started from the upright LQR's closed-loop
  // rollout from the estimate (u_k = clip(K phi(x_k)), K from the terminal
  // cost's Riccati matrix); the plan with the lower merit is kept. The
  // shifted plan of a swing that went past upright keeps the SQP in the
  // basin of going round again, where the pendulum could be caught instead.
  bool lqr_guess = true;
  ThetaCost theta_cost = ThetaCost::kPeriodic;
  // Weight of the pendulum's energy term (CostWeights in shooting.hpp): the
  // squared energy above upright rest, in units of m_p l_c g. Zero is the
  // paper's (no such term). It makes a spinning pendulum as costly as a
  // hanging one, which the periodic theta term alone does not.
  double q_energy = 20.0;
  TerminalCost terminal_cost = TerminalCost::kNone;
  Profile profile = Profile::kDefault;  // the formulation ApplyProfile sets
  Estimator estimator = Estimator::kEkf;
  EkfSettings ekf;

  int num_variables() const { return horizon + 1; }          // u_1..u_N, s
  int num_constraints() const { return 4 * horizon + 1; }     // 2N input, 2N position, s >= 0
};

// Sets the formulation of c.profile: for kPaper theta_cost, q_energy,
// lqr_guess, terminal_cost, position_bound and the estimator take the
// paper's values;
// kDefault leaves them.
void ApplyProfile(NmpcConfig* c);

// Returns an empty string when the configuration is usable, else what is wrong.
std::string ValidateNmpcConfig(const NmpcConfig& c);

}  // namespace nmpc
