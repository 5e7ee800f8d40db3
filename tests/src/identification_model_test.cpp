// The identification model (src/identification_model) against independent
// truths: eq. (17) itself (CartPoleRhs) when the Coulomb friction is zero,
// and the Bullet plant's rigid-belt, zero-inductance limit, whose multibody
// applies the same Coulomb friction as joint forces.

#include "src/identification_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "plant/input_error.hpp"
#include "src/identify.hpp"

namespace nmpc {
namespace {

TEST(IdentificationModel, IsEquation17WithoutCoulombFriction) {
  PhysicalParameters p = LoadPhysicalParameters("scenarios/params/rig.yaml");
  p.cart.coulomb_friction_N = 0.0;
  p.pendulum.coulomb_friction_Nm = 0.0;
  const IdentificationModel m = DeriveIdentificationModel(p, {});
  const LumpedConstants c = DeriveLumpedConstants(p);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> any(-4.0, 4.0);
  for (int i = 0; i < 100; ++i) {
    State x;
    x << any(rng), any(rng), any(rng), any(rng);
    const double u = 0.1 * any(rng);
    const State want = CartPoleRhs(c, x, u);
    const State got = IdentificationRhs(m, x, u);
    for (int r = 0; r < 4; ++r) EXPECT_EQ(got[r], want[r]) << i << " " << r;
  }
}

TEST(IdentificationModel, RefusesASmoothingVelocityThatIsNotPositive) {
  const PhysicalParameters p = LoadPhysicalParameters("scenarios/params/rig.yaml");
  EXPECT_THROW(DeriveIdentificationModel(p, {0.0, 0.05}), InputError);
  EXPECT_THROW(DeriveIdentificationModel(p, {0.01, std::nan("")}), InputError);
}

// Largest difference of p and theta between the model (RK4, 4 steps a
// 25 ms sample) and the Bullet plant in its rigid-belt, zero-inductance
// limit at 20 kHz, over a 5 s chirp from hanging that reverses the cart
// often: with the plant's Coulomb friction in the model, and without.
struct Differences {
  double with_coulomb = 0.0, without = 0.0;
};

Differences AgainstTheRigidBulletPlant() {
  PhysicalParameters p = LoadPhysicalParameters("scenarios/params/rig.yaml");
  p.motor.inductance_H = 0.0;
  p.rail.end_stop_m = 100.0;
  p.cart.coulomb_friction_N = 0.3;
  p.pendulum.coulomb_friction_Nm = 0.002;
  BulletPlantOptions o;
  o.rigid_belt = true;
  o.physics_rate_hz = 20000.0;
  BulletPlant bullet(p, o);
  State x0;
  x0 << 0.0, std::numbers::pi, 0.0, 0.0;
  bullet.Reset(x0);
  RecordedSegment seg;
  for (int k = 0; k < 200; ++k) {
    const double t = 0.025 * k;
    const double u = 0.15 * std::sin(2.0 * std::numbers::pi * (0.3 + 0.25 * t) * t);
    seg.dt.push_back(0.025);
    seg.u.push_back(u);
    seg.p.push_back(bullet.state()[kP]);
    seg.theta.push_back(bullet.state()[kTheta]);
    bullet.Advance(0.025, u);
  }
  Differences d;
  const CoulombSmoothing s{o.coulomb_velocity_scale_m_per_s, o.coulomb_rate_scale_rad_per_s};
  std::vector<double> ps, ths;
  for (const bool with : {true, false}) {
    PhysicalParameters q = p;
    if (!with) q.cart.coulomb_friction_N = q.pendulum.coulomb_friction_Nm = 0.0;
    SimulateSegment(DeriveIdentificationModel(q, s), seg, x0, 4, &ps, &ths);
    double worst = 0.0;
    for (size_t j = 0; j < seg.size(); ++j)
      worst = std::max({worst, std::abs(ps[j] - seg.p[j]), std::abs(ths[j] - seg.theta[j])});
    (with ? d.with_coulomb : d.without) = worst;
  }
  return d;
}

TEST(IdentificationModel, MatchesTheRigidBulletPlantsCoulombFriction) {
  const Differences d = AgainstTheRigidBulletPlant();
  // With the friction in the model, what is left is the Bullet step's
  // first-order error (tests/plant/bullet_plant_test.cpp: 4.6e-4 at 20 kHz
  // over a similar chirp with no friction at all); leaving the friction out
  // costs a hundred times that.
  EXPECT_LT(d.with_coulomb, 5e-4) << d.with_coulomb;
  EXPECT_GT(d.without, 100.0 * d.with_coulomb) << d.without << " vs " << d.with_coulomb;
}

}  // namespace
}  // namespace nmpc
