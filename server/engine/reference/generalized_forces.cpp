#include "engine/reference/generalized_forces.hpp"

#include <stdexcept>

#include "engine/spatial.hpp"

namespace appell::engine {

const Eigen::MatrixXd& generalizedForces(const Model& model, Data& data, int maxOrder) {
  if (maxOrder < 0 || maxOrder + 2 > data.derivativeOrder)
    throw std::invalid_argument("generalizedForces: motionDerivatives must run to order maxOrder + 2 first");
  const Vector3& g = model.gravity;
  // Body wrench W_i = (∫ x × (ẍ − g) dm, ∫ (ẍ − g) dm) about the base origin and its
  // derivatives W_i^(m) = (Σ_a C(m,a) ∫ x^(a) × x^(m+2−a) dm − m c^(m) × g, m c^(m+2) − m g δ_m0).
  for (int i = 0; i < model.nq; ++i) {
    const double mass = model.body[i].mass;
    const Matrix3& sigma = model.secondMoment[i];
    const auto& c = data.comDerivative[i];
    const auto& r = data.rotationDerivative[i];
    for (int m = 0; m <= maxOrder; ++m) {
      Vector3 moment = -mass * c[m].cross(g);
      for (int a = 0; a <= m; ++a) {
        const int b = m + 2 - a;
        moment += binomial(m, a) *
                  (mass * c[a].cross(c[b]) + veeOfSkewPart(r[b] * sigma * r[a].transpose()));
      }
      const Vector3 force = mass * (m == 0 ? Vector3(c[2] - g) : c[m + 2]);
      data.bodyWrench[i][m] << moment, force;
    }
  }
  // From the leaves: W_j = Σ_{i ∈ subtree(j)} W_i, then Q_j^(l) = Σ_a C(l,a) Ŷ_j^(a) · W_j^(l−a).
  for (int j = model.nq - 1; j >= 0; --j) {
    const auto& y = data.twistDerivative[j];
    const auto& w = data.bodyWrench[j];
    for (int l = 0; l <= maxOrder; ++l) {
      double q = 0;
      for (int a = 0; a <= l; ++a) q += binomial(l, a) * pairing(y[a], w[l - a]);
      data.generalizedForce(j, l) = q;
    }
    const int parent = model.parent[j];
    if (parent >= 0)
      for (int l = 0; l <= maxOrder; ++l) data.bodyWrench[parent][l] += w[l];
  }
  return data.generalizedForce;
}

}  // namespace appell::engine
