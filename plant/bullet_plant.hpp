#pragma once
// The high-fidelity plant: the cart-pole as a Bullet multibody (double
// precision) -- a fixed rail, the cart on a prismatic joint, the pendulum
// (rod plus optional tip mass) on a revolute joint perpendicular to the rail
// -- driven through a model of what eq. (17) leaves out:
//   PWM -> motor voltage (saturated at the supply), DC-motor electrics
//   L di/dt = V - R i - K_e w_m, torque K_t i on the rotor and pulley, a
//   toothed belt as a spring-damper between the pulley's arc length and the
//   cart, viscous plus (regularised) Coulomb friction at the cart and the
//   pivot, and hard end stops with restitution beyond the soft limit.
// Units SI; axes: rail along x, z up, pendulum axis along -y so that a
// positive theta leans the pendulum towards -p, as in eq. (17).

#include <memory>
#include <vector>

#include "plant/physical_parameters.hpp"
#include "plant/plant.hpp"

class btMultiBody;

namespace nmpc {

struct BulletPlantOptions {
  // 5 kHz: the stiffest mode is the rotor on the belt, sqrt(k r^2 / J_m) ~
  // 700 rad/s for the shipped rig (a 9 ms period); 0.2 ms resolves it with
  // ~45 steps a period, and h w = 0.14 keeps semi-implicit Euler accurate.
  double physics_rate_hz = 5000.0;
  bool rigid_belt = false;     // cart locked to the pulley (rotor inertia lumped in)
  // Friction is regularised as F_c tanh(v / v_eps): smooth, so the explicit
  // integrator stays stable (h F_c / (M v_eps) << 2), with no stick state to
  // switch; below v_eps the friction fades linearly, which slightly
  // under-models stiction.
  double coulomb_velocity_scale_m_per_s = 0.01;
  double coulomb_rate_scale_rad_per_s = 0.05;
};

// A force of given magnitude and direction held over [start, start + duration).
struct Disturbance {
  enum class Where { kTip, kCart } where = Where::kTip;
  double start_s = 0.0;
  double duration_s = 0.0;
  double force_N = 0.0;    // magnitude, >= 0
  double angle_rad = 0.0;  // kTip: direction in the x-z plane, from +x towards +z
  int sign = 1;            // kCart: along the rail, +1 towards +x, -1 towards -x
};

class BulletPlant final : public Plant {
 public:
  BulletPlant(const PhysicalParameters& params, const BulletPlantOptions& options = {});
  ~BulletPlant() override;
  BulletPlant(const BulletPlant&) = delete;
  BulletPlant& operator=(const BulletPlant&) = delete;

  std::string_view name() const override { return "bullet"; }
  void Reset(const State& x0) override;
  void Advance(double dt, double u) override;
  State state() const override;
  double time() const override { return t_; }
  double cart_encoder_position() const override;  // r * motor shaft angle

  // Throws std::invalid_argument unless the times and force are finite, the
  // force and duration >= 0 and the sign is +1 or -1.
  void AddDisturbance(const Disturbance& d);

  // Drive-train state, for tests and logs.
  double motor_current_A() const { return current_; }
  double motor_rate_rad_per_s() const { return rotor_rate_; }
  double physics_step_s() const { return h_; }
  // Total mechanical energy (kinetic + potential of cart, pendulum and rotor,
  // plus the belt's spring energy), J; potential zero at the pivot height.
  double MechanicalEnergy() const;
  long end_stop_impacts() const override { return impacts_; }

 private:
  void Step(double h, double u);

  PhysicalParameters p_;
  BulletPlantOptions o_;
  double h_;
  std::unique_ptr<btMultiBody> body_;
  struct Scratch;
  std::unique_ptr<Scratch> scratch_;
  std::vector<Disturbance> disturbances_;
  double t_ = 0.0;
  double rotor_angle_ = 0.0;  // motor shaft, rad
  double rotor_rate_ = 0.0;
  double current_ = 0.0;
  long impacts_ = 0;
  // Derived once.
  double com_ = 0.0, pivot_inertia_ = 0.0, pendulum_mass_ = 0.0, cart_link_mass_ = 0.0;
};

}  // namespace nmpc
