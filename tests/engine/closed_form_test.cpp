// One body about a fixed axis: the closed forms of MATH.md §8 (paper eq. 37, 38 corrected).
#include <gtest/gtest.h>

#include <cmath>

#include "engine/reference/acceleration_energy.hpp"
#include "engine/reference/generalized_forces.hpp"
#include "model/urdf_loader.hpp"
#include "support/checks.hpp"
#include "support/robots.hpp"

namespace appell {
namespace {

using engine::Data;
using test::relativelyNear;

constexpr double kInertia = 0.7;  // kg·m² about the axis
constexpr double kMass = 2.0, kRadius = 0.4;

double closedFormEnergy(int p, const Eigen::MatrixXd& qk) {
  const double a = qk(0, 1), b = qk(0, 2), c = qk(0, 3), d = qk(0, 4);
  switch (p) {
    case 0: return 0.5 * kInertia * a * a;
    case 1: return 0.5 * kInertia * (b * b + std::pow(a, 4));
    case 2: return 0.5 * kInertia * (c * c - 2 * std::pow(a, 3) * c + 9 * a * a * b * b + std::pow(a, 6));
    default:
      return 0.5 * kInertia *
             (d * d - 12 * a * a * b * d + 16 * a * a * c * c + 24 * a * b * b * c - 8 * std::pow(a, 5) * c +
              9 * std::pow(b, 4) + 30 * std::pow(a, 4) * b * b + std::pow(a, 8));
  }
}

class PendulumTest : public ::testing::Test {
 protected:
  // Gravity along the axis: no gravity torque, so Q = I q̈.
  engine::Model model = model::loadUrdf(test::pendulumUrdf(kMass, kRadius, kInertia));
  Data data{model};
};

TEST_F(PendulumTest, EnergiesMatchTheClosedFormsAtRandomStates) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::MatrixXd qk = test::randomState(1, 4, rng, 3.0);
    engine::motionDerivatives(model, data, qk);
    engine::accelerationEnergies(model, data, qk, 3);
    for (int p = 0; p <= 3; ++p) EXPECT_TRUE(relativelyNear(data.energy(p), closedFormEnergy(p, qk), 1e-12)) << "p = " << p;
  }
}

TEST_F(PendulumTest, GradientsAndForcesMatchTheClosedForms) {
  std::mt19937 rng(8);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::MatrixXd qk = test::randomState(1, 4, rng, 2.0);
    const double a = qk(0, 1), b = qk(0, 2), c = qk(0, 3), d = qk(0, 4);
    engine::motionDerivatives(model, data, qk);
    engine::accelerationEnergies(model, data, qk, 3);
    engine::generalizedForces(model, data, 2);
    EXPECT_TRUE(relativelyNear(data.energyGradient(0, 0), kInertia * a, 1e-12));       // momentum
    EXPECT_TRUE(relativelyNear(data.energyGradient(0, 1), kInertia * b, 1e-12));       // Gibbs–Appell: Q without gravity
    EXPECT_TRUE(relativelyNear(data.energyGradient(0, 2), kInertia * (c - a * a * a), 1e-12));  // MATH.md §9
    // ∂E^(3)/∂q⁗ from differentiating the closed form of E^(3) in q⁗.
    EXPECT_TRUE(relativelyNear(data.energyGradient(0, 3), kInertia * (d - 6 * a * a * b), 1e-12));
    EXPECT_TRUE(relativelyNear(data.generalizedForce(0, 0), kInertia * b, 1e-12));
    EXPECT_TRUE(relativelyNear(data.generalizedForce(0, 1), kInertia * c, 1e-12));
    EXPECT_TRUE(relativelyNear(data.generalizedForce(0, 2), kInertia * d, 1e-12));
  }
}

TEST_F(PendulumTest, HighestPartIsTheEnergyLessItsValueWithoutTheHighestDerivative) {
  const Eigen::MatrixXd qk = (Eigen::MatrixXd(1, 5) << 0.3, 1.1, -0.7, 2.0, -1.3).finished();
  engine::motionDerivatives(model, data, qk);
  engine::accelerationEnergies(model, data, qk, 3);
  for (int p = 0; p <= 3; ++p) {
    Eigen::MatrixXd rest = qk;
    rest(0, p + 1) = 0;
    EXPECT_TRUE(relativelyNear(data.energyHighest(p), closedFormEnergy(p, qk) - closedFormEnergy(p, rest), 1e-12));
  }
}

TEST_F(PendulumTest, GravityAcrossTheAxisAddsTheStaticTorque) {
  engine::Model tilted = model;
  tilted.gravity = engine::Vector3(0, -9.81, 0);  // the centre of mass sits on +x at q = 0
  Data d(tilted);
  const Eigen::MatrixXd qk = (Eigen::MatrixXd(1, 5) << 0.6, 0.0, 0.0, 0.0, 0.0).finished();
  engine::motionDerivatives(tilted, d, qk);
  engine::generalizedForces(tilted, d, 2);
  EXPECT_NEAR(d.generalizedForce(0, 0), kMass * 9.81 * kRadius * std::cos(0.6), 1e-12);
}

}  // namespace
}  // namespace appell
