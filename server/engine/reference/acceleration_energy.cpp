#include "engine/reference/acceleration_energy.hpp"

#include <stdexcept>

#include "engine/spatial.hpp"

namespace appell::engine {
namespace {

// ½ ∫ |ẋ|² dm for a body whose points move as x^(k) = c^(k) + R^(k) s (s from the centre of mass).
double bodyEnergyOf(double mass, const Matrix3& secondMoment, const Vector3& comRate, const Matrix3& rotationRate) {
  return 0.5 * (mass * comRate.squaredNorm() + (rotationRate * secondMoment).cwiseProduct(rotationRate).sum());
}

// ∫ x^(a) × x^(b) dm = m c^(a) × c^(b) + vee(R^(b) Σ R^(a)ᵀ − R^(a) Σ R^(b)ᵀ).
Vector3 momentOfPair(double mass, const Matrix3& secondMoment, const Vector3& ca, const Matrix3& ra,
                     const Vector3& cb, const Matrix3& rb) {
  return mass * ca.cross(cb) + veeOfSkewPart(rb * secondMoment * ra.transpose());
}

}  // namespace

const Eigen::VectorXd& accelerationEnergies(const Model& model, Data& data, const JointDerivatives& qk,
                                            int maxOrder) {
  if (maxOrder < 0 || maxOrder + 1 > data.derivativeOrder || qk.cols() < maxOrder + 2)
    throw std::invalid_argument("accelerationEnergies: motionDerivatives must run to order maxOrder + 1 first");
  for (int p = 0; p <= maxOrder; ++p) {
    double total = 0, highest = 0;
    for (int i = 0; i < model.nq; ++i) {
      const double m = model.body[i].mass;
      const Matrix3& sigma = model.secondMoment[i];
      const Vector3& c = data.comDerivative[i][0];
      const Matrix3& r = data.rotationDerivative[i][0];
      const Vector3& cp = data.comDerivative[i][p + 1];
      const Matrix3& rp = data.rotationDerivative[i][p + 1];
      const double e = bodyEnergyOf(m, sigma, cp, rp);
      data.bodyEnergy(i, p) = e;
      total += e;

      // q^(p+1) enters r^(p+1) only through Û_i r with U_i = Σ_{j ∈ anc(i)} Ŷ_j q_j^(p+1) (§9);
      // the rest b = r^(p+1) − Û_i r carries no q^(p+1), so the highest part is E − ½∫|b|².
      const int parent = model.parent[i];
      data.highestTwist[i] = (parent >= 0 ? data.highestTwist[parent] : Vector6::Zero()) +
                             qk(i, p + 1) * data.jointTwistWorld[i];
      const Vector3 wu = angular(data.highestTwist[i]);
      const Vector3 cRest = cp - linear(data.highestTwist[i]) - wu.cross(c);
      const Matrix3 rRest = rp - skew(wu) * r;
      highest += e - bodyEnergyOf(m, sigma, cRest, rRest);

      // tr(A_ij J_i T_i^(p+1)ᵀ) = Ŷ_j · (∫ x × x^(p+1) dm, ∫ x^(p+1) dm)
      data.subtreeWrench[i] << momentOfPair(m, sigma, c, r, cp, rp), m * cp;
    }
    data.energy(p) = total;
    data.energyHighest(p) = highest;
    // Accumulate from the leaves: the gradient for joint j sums over the bodies it moves.
    for (int i = model.nq - 1; i >= 0; --i) {
      data.energyGradient(i, p) = pairing(data.jointTwistWorld[i], data.subtreeWrench[i]);
      if (model.parent[i] >= 0) data.subtreeWrench[model.parent[i]] += data.subtreeWrench[i];
    }
  }
  return data.energy;
}

}  // namespace appell::engine
