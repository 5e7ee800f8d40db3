#include "plant/bullet_plant.hpp"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <LinearMath/btAlignedObjectArray.h>

#include <algorithm>
#include <cmath>
#include "plant/contract.hpp"
#include "plant/lumped_constants.hpp"

namespace nmpc {

static_assert(sizeof(btScalar) == sizeof(double), "the Bullet plant needs Bullet built in double precision");

namespace {
constexpr int kCart = 0;      // link index of the cart (prismatic along x)
constexpr int kPendulum = 1;  // link index of the pendulum (revolute about -y)
}  // namespace

struct BulletPlant::Scratch {
  btAlignedObjectArray<btScalar> r;
  btAlignedObjectArray<btVector3> v;
  btAlignedObjectArray<btMatrix3x3> m;
};

BulletPlant::BulletPlant(const PhysicalParameters& params, const BulletPlantOptions& options)
    : p_(params), o_(options), h_(1.0 / options.physics_rate_hz), scratch_(std::make_unique<Scratch>()) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  NMPC_DEMAND(positive(options.physics_rate_hz) && positive(options.coulomb_velocity_scale_m_per_s) &&
                  positive(options.coulomb_rate_scale_rad_per_s),
              "BulletPlant: physics rate {} Hz and friction velocity scales {} m/s, {} rad/s must be finite and > 0",
              options.physics_rate_hz, options.coulomb_velocity_scale_m_per_s, options.coulomb_rate_scale_rad_per_s);
  const RigidDriveModel rd = DeriveRigidDriveModel(params);  // validates the set
  com_ = rd.com_distance_m;
  pivot_inertia_ = rd.pivot_inertia_kgm2;
  pendulum_mass_ = rd.pendulum_mass_kg;
  const double r = p_.drive.pulley_radius_m;
  cart_link_mass_ = p_.cart.mass_kg + (o_.rigid_belt ? p_.motor.rotor_inertia_kgm2 / (r * r) : 0.0);

  const double L = p_.pendulum.rod_length_m;
  const double j_com = pivot_inertia_ - pendulum_mass_ * com_ * com_;  // about the COM, axis y
  // The other two principal inertias do not enter the planar motion; give
  // them plausible positive values (a thin rod about its axis: tiny).
  const btVector3 pend_inertia(j_com, j_com, 1e-6 * pendulum_mass_ * L * L + 1e-12);
  const btVector3 cart_inertia(1e-3, 1e-3, 1e-3);

  body_ = std::make_unique<btMultiBody>(2, 0.0, btVector3(0, 0, 0), /*fixedBase=*/true,
                                        /*canSleep=*/false);
  body_->setupPrismatic(kCart, cart_link_mass_, cart_inertia, -1, btQuaternion::getIdentity(),
                        btVector3(1, 0, 0), btVector3(0, 0, 0), btVector3(0, 0, 0), true);
  body_->setupRevolute(kPendulum, pendulum_mass_, pend_inertia, kCart, btQuaternion::getIdentity(),
                       btVector3(0, -1, 0), btVector3(0, 0, 0), btVector3(0, 0, com_), true);
  body_->finalizeMultiDof();
  body_->setLinearDamping(0.0);
  body_->setAngularDamping(0.0);
  body_->setMaxCoordinateVelocity(1e6);
  body_->setCanSleep(false);
  body_->setUseGyroTerm(true);
  Reset(State::Zero());
}

BulletPlant::~BulletPlant() = default;

void BulletPlant::Reset(const State& x0) {
  NMPC_DEMAND(x0.allFinite(), "BulletPlant::Reset: the state ({}, {}, {}, {}) is not finite", x0[0], x0[1], x0[2],
              x0[3]);
  body_->setJointPos(kCart, x0[kP]);
  body_->setJointVel(kCart, x0[kV]);
  body_->setJointPos(kPendulum, x0[kTheta]);
  body_->setJointVel(kPendulum, x0[kOmega]);
  body_->clearForcesAndTorques();
  const double r = p_.drive.pulley_radius_m;
  rotor_angle_ = x0[kP] / r;  // belt relaxed
  rotor_rate_ = x0[kV] / r;
  current_ = 0.0;
  t_ = 0.0;
  impacts_ = 0;
}

State BulletPlant::state() const {
  State x;
  x << body_->getJointPos(kCart), body_->getJointPos(kPendulum), body_->getJointVel(kCart),
      body_->getJointVel(kPendulum);
  return x;
}

double BulletPlant::cart_encoder_position() const {
  return o_.rigid_belt ? body_->getJointPos(kCart) : p_.drive.pulley_radius_m * rotor_angle_;
}

double BulletPlant::MechanicalEnergy() const {
  const State x = state();
  const double c = std::cos(x[kTheta]);
  const double kinetic = 0.5 * (cart_link_mass_ + pendulum_mass_) * x[kV] * x[kV] -
                         pendulum_mass_ * com_ * c * x[kV] * x[kOmega] +
                         0.5 * pivot_inertia_ * x[kOmega] * x[kOmega];
  const double potential = pendulum_mass_ * p_.gravity_m_per_s2 * com_ * c;
  double drive = 0.0;
  if (!o_.rigid_belt) {
    const double stretch = p_.drive.pulley_radius_m * rotor_angle_ - x[kP];
    drive = 0.5 * p_.motor.rotor_inertia_kgm2 * rotor_rate_ * rotor_rate_ +
            0.5 * p_.drive.belt_stiffness_N_per_m * stretch * stretch;
  }
  return kinetic + potential + drive;
}

void BulletPlant::AddDisturbance(const Disturbance& d) {
  const bool finite = std::isfinite(d.start_s) && std::isfinite(d.duration_s) && std::isfinite(d.force_N) &&
                      std::isfinite(d.angle_rad);
  NMPC_DEMAND(finite && d.duration_s >= 0.0 && d.force_N >= 0.0 && (d.sign == 1 || d.sign == -1),
              "BulletPlant::AddDisturbance: start {} s, duration {} s, force {} N, angle {} rad, sign {}: "
              "each finite, duration and force >= 0, sign +1 or -1",
              d.start_s, d.duration_s, d.force_N, d.angle_rad, d.sign);
  disturbances_.push_back(d);
}

void BulletPlant::Advance(double dt, double u) {
  NMPC_DEMAND(std::isfinite(dt) && std::isfinite(u), "BulletPlant::Advance: dt = {} s, u = {}", dt, u);
  if (!(dt > 0.0)) return;
  // Whole physics steps, the last one shortened to land exactly on t + dt.
  const double t_end = t_ + dt;
  while (t_end - t_ > 1e-12) {
    const double h = std::min(h_, t_end - t_);
    Step(h, u);
  }
  t_ = t_end;
}

void BulletPlant::Step(double h, double u) {
  const MotorParameters& m = p_.motor;
  const DriveParameters& d = p_.drive;
  const double r = d.pulley_radius_m;
  const State x = state();

  // Motor voltage from PWM, saturated at the supply.
  const double voltage = std::clamp(u, -1.0, 1.0) * d.supply_voltage_V;
  const double w_m = o_.rigid_belt ? x[kV] / r : rotor_rate_;
  // The electrical time constant L/R (~70 us) is below the physics step: the
  // current is advanced by the exact solution for V and w_m held over h.
  const double i_ss = (voltage - m.back_emf_constant_Vs_per_rad * w_m) / m.resistance_ohm;
  if (m.inductance_H > 0.0) {
    current_ = i_ss + (current_ - i_ss) * std::exp(-h * m.resistance_ohm / m.inductance_H);
  } else {
    current_ = i_ss;
  }
  const double torque = m.torque_constant_Nm_per_A * current_;

  // Belt: spring-damper between the pulley's arc length and the cart.
  double cart_force;
  if (o_.rigid_belt) {
    cart_force = torque / r;
  } else {
    const double stretch = r * rotor_angle_ - x[kP];
    const double stretch_rate = r * rotor_rate_ - x[kV];
    const double belt = d.belt_stiffness_N_per_m * stretch + d.belt_damping_Ns_per_m * stretch_rate;
    cart_force = belt;
    // Rotor: J_m w' = K_t i - r F_belt (semi-implicit Euler, as Bullet's).
    rotor_rate_ += h * (torque - r * belt) / m.rotor_inertia_kgm2;
    rotor_angle_ += h * rotor_rate_;
  }
  cart_force -= p_.cart.viscous_friction_Ns_per_m * x[kV] +
                p_.cart.coulomb_friction_N * std::tanh(x[kV] / o_.coulomb_velocity_scale_m_per_s);
  const double pivot_torque =
      -p_.pendulum.viscous_friction_Nms_per_rad * x[kOmega] -
      p_.pendulum.coulomb_friction_Nm * std::tanh(x[kOmega] / o_.coulomb_rate_scale_rad_per_s);

  body_->addJointTorque(kCart, cart_force);
  body_->addJointTorque(kPendulum, pivot_torque);
  body_->addLinkForce(kPendulum, btVector3(0, 0, -pendulum_mass_ * p_.gravity_m_per_s2));

  // Disturbances active at the start of the step.
  for (const Disturbance& dist : disturbances_) {
    if (t_ < dist.start_s || t_ >= dist.start_s + dist.duration_s) continue;
    if (dist.where == Disturbance::Where::kCart) {
      body_->addJointTorque(kCart, dist.force_N * dist.sign);
    } else {
      // A force at the tip is the same force at the COM plus the torque of
      // its offset: on the joint coordinate, tau = (tip - com) x F along -y.
      const double fx = dist.force_N * std::cos(dist.angle_rad);
      const double fz = dist.force_N * std::sin(dist.angle_rad);
      const double arm = p_.pendulum.rod_length_m - com_;
      const double th = x[kTheta];
      // tip - com = arm * (-sin th, 0, cos th); moment about -y of that offset.
      const double ox = -arm * std::sin(th), oz = arm * std::cos(th);
      const double moment_y = oz * fx - ox * fz;  // (o x F)_y
      body_->addLinkForce(kPendulum, btVector3(fx, 0, fz));
      body_->addJointTorque(kPendulum, -moment_y);
    }
  }

  body_->computeAccelerationsArticulatedBodyAlgorithmMultiDof(h, scratch_->r, scratch_->v, scratch_->m,
                                                              false, false, false);
  body_->stepPositionsMultiDof(h);
  body_->clearForcesAndTorques();
  t_ += h;

  // Hard end stops: a rigid impact on the cart coordinate with restitution e.
  // The impulse on the cart also changes w through the coupling of the mass
  // matrix: dw = dv m_p l_c cos(th) / J_p.
  const double stop = p_.rail.end_stop_m;
  const double pos = body_->getJointPos(kCart);
  if (std::abs(pos) > stop) {
    const double side = pos > 0.0 ? 1.0 : -1.0;
    const double v = body_->getJointVel(kCart);
    body_->setJointPos(kCart, side * stop);
    if (v * side > 0.0) {
      const double dv = -(1.0 + p_.rail.restitution) * v;
      const double th = body_->getJointPos(kPendulum);
      body_->setJointVel(kCart, v + dv);
      body_->setJointVel(kPendulum, body_->getJointVel(kPendulum) +
                                        dv * pendulum_mass_ * com_ * std::cos(th) / pivot_inertia_);
      ++impacts_;
    }
  }
}

}  // namespace nmpc
