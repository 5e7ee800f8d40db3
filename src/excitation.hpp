#pragma once
// The open-loop input of an identification experiment (scenarios/
// excitation.yaml, docs/identify.md): a signal in PWM that the controller's
// loop sends in place of the NMPC's command, with the pendulum hanging. A
// weak proportional pull on the measured cart position keeps the cart within
// the rail (an open-loop signal alone lets it drift: the drive integrates
// any mean of the input into position); it is part of the logged u, so the
// fit sees the input the motor got, whatever made it.

namespace nmpc {

enum class ExcitationSignal {
  kNone,   // the NMPC controls (every scenario but an experiment's)
  kChirp,  // a sine whose frequency rises linearly from f_start_hz to f_end_hz over sweep_s
  kPrbs,   // a maximum-length pseudo-random binary sequence (9-bit LFSR), one bit every bit_s
};

struct ExcitationConfig {
  ExcitationSignal signal = ExcitationSignal::kNone;
  double amplitude = 0.12;            // PWM
  double start_s = 0.5;               // the signal starts here (run time); 0 before
  double f_start_hz = 0.2;            // chirp
  double f_end_hz = 2.5;              // chirp
  double sweep_s = 20.0;              // chirp: the sweep's length; 0 after it
  double bit_s = 0.1;                 // PRBS: each bit is held this long; 0 after 511 bits
  double position_gain_per_m = 0.3;   // PWM subtracted per metre of measured p
};

bool IsOpenLoop(const ExcitationConfig& c);

// The signal alone at run time t (s): 0 before start_s and after its end.
double ExcitationSignalValue(const ExcitationConfig& c, double t);

// The command at run time t given the measured cart position: the signal
// minus position_gain_per_m * p_measured (the caller clamps it to u_max).
double ExcitationCommand(const ExcitationConfig& c, double t, double p_measured);

}  // namespace nmpc
