// The Bullet plant against independent truths: the CVODE reference plant in
// the ideal limit, conservation of energy, the DC motor's analytic steady
// state and time constant, the encoders' quantisation, the end stops.
// Every test here is named Bullet*, so `ctest -R bullet` selects them.

#include "plant/bullet_plant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "plant/encoder.hpp"
#include "plant/lumped_constants.hpp"
#include "plant/reference_plant.hpp"
#include "tests/plant/contract_expect.hpp"

namespace nmpc {
namespace {

PhysicalParameters IdealRig() {
  PhysicalParameters p;
  p.cart.coulomb_friction_N = 0.0;
  p.pendulum.coulomb_friction_Nm = 0.0;
  p.motor.inductance_H = 0.0;
  p.rail.end_stop_m = 100.0;
  return p;
}

double Chirp(double t) { return 0.3 * std::sin(2.0 * std::numbers::pi * (0.3 + 0.25 * t) * t); }

// Largest state difference over a 5 s chirp from hanging, sampled every 25 ms.
double IdealLimitError(double physics_rate_hz) {
  const PhysicalParameters p = IdealRig();
  BulletPlantOptions o;
  o.rigid_belt = true;
  o.physics_rate_hz = physics_rate_hz;
  BulletPlant bullet(p, o);
  ReferencePlant ref(DeriveLumpedConstants(p));
  State x0;
  x0 << 0.0, std::numbers::pi, 0.0, 0.0;
  bullet.Reset(x0);
  ref.Reset(x0);
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    const double u = Chirp(0.025 * k);
    bullet.Advance(0.025, u);
    ref.Advance(0.025, u);
    const State e = bullet.state() - ref.state();
    worst = std::max(worst, e.cwiseAbs().maxCoeff());
  }
  return worst;
}

TEST(BulletIdealLimit, AgreesWithTheReferencePlantAndConvergesWithTheStep) {
  // Bullet integrates by semi-implicit Euler, first order: the error is O(h)
  // and halves when h halves; CVODE (rtol 1e-10) stands for the exact solution.
  const double e1 = IdealLimitError(5000.0);
  const double e2 = IdealLimitError(10000.0);
  const double e4 = IdealLimitError(20000.0);
  EXPECT_LT(e1, 5e-3) << "h = 0.2 ms";  // measured 1.9e-3 (rad or m or per s), then 9.3e-4, 4.6e-4
  EXPECT_LT(e2, 0.6 * e1);
  EXPECT_LT(e4, 0.6 * e2);
  EXPECT_GT(e4, 1e-9);  // a real difference: the two plants are not the same code
}

TEST(BulletEnergy, FrictionlessFreeSwingConservesEnergy) {
  PhysicalParameters p = IdealRig();
  p.cart.viscous_friction_Ns_per_m = 0.0;
  p.pendulum.viscous_friction_Nms_per_rad = 0.0;
  p.drive.belt_damping_Ns_per_m = 0.0;
  // A motor without back-EMF coupling: the open-circuit rotor only adds inertia.
  p.motor.torque_constant_Nm_per_A = 1e-12;
  p.motor.back_emf_constant_Vs_per_rad = 1e-12;
  BulletPlant plant(p);  // flexible belt, 5 kHz
  State x0;
  x0 << 0.0, 2.0, 0.3, 0.0;
  plant.Reset(x0);
  const double e0 = plant.MechanicalEnergy();
  double worst = 0.0;
  for (int k = 0; k < 1000; ++k) {
    plant.Advance(0.01, 0.0);
    worst = std::max(worst, std::abs(plant.MechanicalEnergy() - e0));
  }
  // Semi-implicit Euler does not drift secularly; its energy error stays
  // bounded at O(h). Stated drift: 0.2 % of the swing's energy scale over 10 s.
  const double scale = std::abs(e0) + p.pendulum.rod_mass_kg * p.gravity_m_per_s2 * p.pendulum.rod_length_m;
  EXPECT_LT(worst, 2e-3 * scale) << "worst |E - E0| = " << worst << " J";
  EXPECT_NEAR(plant.time(), 10.0, 1e-9);
}

TEST(BulletMotor, ConstantPwmReachesTheAnalyticSteadySpeed) {
  PhysicalParameters p = IdealRig();
  p.pendulum.viscous_friction_Nms_per_rad = 0.05;  // let the swing die out
  BulletPlant plant(p);  // flexible belt, inductance set below
  plant.Reset(State::Zero());
  const double u = 0.2;
  for (int k = 0; k < 800; ++k) plant.Advance(0.025, u);  // 20 s on a long rail
  const RigidDriveModel m = DeriveRigidDriveModel(p);
  const double v_ss = m.force_per_pwm_N * u / (m.back_emf_damping_Ns_per_m + p.cart.viscous_friction_Ns_per_m);
  EXPECT_NEAR(plant.state()[kV], v_ss, 1e-3 * v_ss);
  EXPECT_NEAR(plant.motor_rate_rad_per_s(), v_ss / p.drive.pulley_radius_m, 1e-3 * v_ss / p.drive.pulley_radius_m);
}

TEST(BulletMotor, CurrentRisesWithTheElectricalTimeConstant) {
  PhysicalParameters p = IdealRig();
  p.motor.inductance_H = 2e-3;      // tau_e = L / R = 0.77 ms
  p.motor.rotor_inertia_kgm2 = 10.0;  // a stalled rotor: back-EMF stays < 1e-4 of V over 3 tau_e
  BulletPlantOptions o;
  o.physics_rate_hz = 100000.0;
  BulletPlant plant(p, o);
  plant.Reset(State::Zero());
  const double u = 0.3;
  const double tau = p.motor.inductance_H / p.motor.resistance_ohm;
  const double i_stall = u * p.drive.supply_voltage_V / p.motor.resistance_ohm;
  plant.Advance(tau, u);
  // Stalled: i(t) = i_stall (1 - exp(-t / tau_e)).
  EXPECT_NEAR(plant.motor_current_A() / i_stall, 1.0 - std::exp(-1.0), 1e-3);
  plant.Advance(2.0 * tau, u);
  EXPECT_NEAR(plant.motor_current_A() / i_stall, 1.0 - std::exp(-3.0), 1e-3);
}

TEST(BulletEncoders, QuantiseAtTheConfiguredStepsAndKeepTheSignThroughAFullTurn) {
  PhysicalParameters p = IdealRig();
  p.encoders.pendulum_counts_per_rev = 1000;
  p.encoders.cart_counts_per_rev = 512;
  BulletPlant plant(p);
  State x0;
  x0 << 0.0, 0.0, 0.0, 12.0;  // spinning fast enough to go over the top
  plant.Reset(x0);
  QuadratureEncoder pend(p.encoders.pendulum_counts_per_rev);
  QuadratureEncoder cart(p.encoders.cart_counts_per_rev, p.drive.pulley_radius_m);
  pend.Reset(0.0);
  cart.Reset(plant.cart_encoder_position());
  EXPECT_DOUBLE_EQ(pend.step(), 2.0 * std::numbers::pi / 1000.0);
  EXPECT_DOUBLE_EQ(cart.step(), 2.0 * std::numbers::pi * p.drive.pulley_radius_m / 512.0);
  double prev = pend.Measure(plant.state()[kTheta]);
  bool turned = false;
  for (int k = 0; k < 2000 && !turned; ++k) {
    plant.Advance(0.0005, 0.0);
    const double th = plant.state()[kTheta];
    const double meas = pend.Measure(th);
    EXPECT_GE(meas, prev);                    // counts only up while spinning up
    EXPECT_LE(std::abs(meas - th), pend.step());
    const double q = meas / pend.step();
    EXPECT_NEAR(q, std::round(q), 1e-9);      // a whole number of counts
    prev = meas;
    turned = th > 2.0 * std::numbers::pi;
  }
  EXPECT_TRUE(turned);
  EXPECT_GE(pend.Count(plant.state()[kTheta]), 1000);
  const double cm = cart.Measure(plant.cart_encoder_position());
  EXPECT_LE(std::abs(cm - plant.cart_encoder_position()), cart.step());
}

TEST(BulletEndStop, DrivingIntoTheEndLeavesTheCartAtTheStopNeverBeyond) {
  PhysicalParameters p;  // realistic rig, flexible belt
  BulletPlant plant(p);
  plant.Reset(State::Zero());
  double max_p = 0.0;
  for (int k = 0; k < 4000; ++k) {  // 4 s at full PWM
    plant.Advance(0.001, 1.0);
    max_p = std::max(max_p, plant.state()[kP]);
  }
  EXPECT_LE(max_p, p.rail.end_stop_m);
  EXPECT_GT(plant.end_stop_impacts(), 0);
  EXPECT_NEAR(plant.state()[kP], p.rail.end_stop_m, 1e-3);
  // And the other way.
  for (int k = 0; k < 4000; ++k) {
    plant.Advance(0.001, -1.0);
    EXPECT_GE(plant.state()[kP], -p.rail.end_stop_m);
  }
  EXPECT_NEAR(plant.state()[kP], -p.rail.end_stop_m, 1e-3);
}

TEST(BulletDisturbance, TipImpulseChangesAngularMomentumByItsMoment) {
  // A short horizontal push at the tip of a hanging pendulum on a held cart
  // (huge cart mass): the angular impulse about the pivot is F dt L, so
  // J_p dw = F dt L cos(theta) with theta = pi (lever arm sign included).
  PhysicalParameters p = IdealRig();
  p.cart.mass_kg = 1e6;
  p.pendulum.viscous_friction_Nms_per_rad = 0.0;
  BulletPlantOptions o;
  o.rigid_belt = true;
  o.physics_rate_hz = 100000.0;
  BulletPlant plant(p, o);
  State x0;
  x0 << 0.0, std::numbers::pi, 0.0, 0.0;
  plant.Reset(x0);
  Disturbance d;
  d.where = Disturbance::Where::kTip;
  d.start_s = 0.0;
  d.duration_s = 0.002;
  d.force_N = 5.0;
  d.angle_rad = 0.0;  // +x
  plant.AddDisturbance(d);
  plant.Advance(0.002, 0.0);
  const RigidDriveModel m = DeriveRigidDriveModel(p);
  // Tip at (p - L sin th, L cos th): a +x force gives d(omega) = -F L cos(th) dt / J_p.
  const double expected = -5.0 * 0.002 * p.pendulum.rod_length_m * std::cos(std::numbers::pi) / m.pivot_inertia_kgm2;
  EXPECT_NEAR(plant.state()[kOmega], expected, 0.02 * std::abs(expected));
}

TEST(BulletDisturbance, CartPushActsAlongTheRailBySign) {
  // From rest, hanging: a push towards +x and one towards -x are mirror
  // images, and the first moves the cart towards +x.
  const PhysicalParameters p = IdealRig();
  State x0;
  x0 << 0.0, std::numbers::pi, 0.0, 0.0;
  double v[2] = {};
  for (int i = 0; i < 2; ++i) {
    BulletPlant plant(p);
    plant.Reset(x0);
    Disturbance d;
    d.where = Disturbance::Where::kCart;
    d.duration_s = 0.01;
    d.force_N = 2.0;
    d.sign = i == 0 ? 1 : -1;
    plant.AddDisturbance(d);
    plant.Advance(0.02, 0.0);
    v[i] = plant.state()[kV];
  }
  EXPECT_GT(v[0], 1e-3);
  EXPECT_NEAR(v[1], -v[0], 1e-9 * v[0]);
}

TEST(BulletDisturbance, RejectsASignOtherThanPlusOrMinusOne) {
  BulletPlant plant(IdealRig());
  Disturbance d;
  d.where = Disturbance::Where::kCart;
  d.sign = 0;
  EXPECT_CONTRACT_VIOLATION(plant.AddDisturbance(d), "BulletPlant::AddDisturbance: .* sign 0");
}

}  // namespace
}  // namespace nmpc
