#include "engine/reference/motion_derivatives.hpp"

#include <stdexcept>

#include "engine/forward_kinematics.hpp"
#include "engine/spatial.hpp"

namespace appell::engine {

void motionDerivatives(const Model& model, Data& data, const JointDerivatives& qk) {
  const int order = static_cast<int>(qk.cols()) - 1;
  if (qk.rows() != model.nq || order < 1 || order > data.maxDerivative)
    throw std::invalid_argument("motionDerivatives: qk must be nq × (K+1) with 1 <= K <= data.maxDerivative");
  forwardKinematics(model, data, qk.col(0));
  data.derivativeOrder = order;

  for (int i = 0; i < model.nq; ++i) {
    const int parent = model.parent[i];
    auto& y = data.twistDerivative[i];
    auto& v = data.velocityDerivative[i];
    y[0] = data.jointTwistWorld[i];
    for (int l = 0; l < order; ++l) {
      // d/dt Ŷ_i = [V̂_parent, Ŷ_i]  =>  Ŷ_i^(l) = Σ_a C(l−1, a) [V̂_parent^(a), Ŷ_i^(l−1−a)]
      if (l > 0) {
        y[l].setZero();
        if (parent >= 0)
          for (int a = 0; a < l; ++a)
            y[l] += binomial(l - 1, a) * lieBracket(data.velocityDerivative[parent][a], y[l - 1 - a]);
      }
      // V_i = V_parent + Ŷ_i q̇_i  =>  V_i^(l) = V_parent^(l) + Σ_a C(l, a) Ŷ_i^(a) q_i^(l+1−a)
      v[l] = parent >= 0 ? data.velocityDerivative[parent][l] : Vector6::Zero();
      for (int a = 0; a <= l; ++a) v[l] += binomial(l, a) * qk(i, l + 1 - a) * y[a];
    }

    // Ṙ = (ω×) R and ċ = v + ω × c, differentiated by Leibniz (MATH.md §3):
    // R^(k+1) = Σ_l C(k,l) (ω^(l)×) R^(k−l),  c^(k+1) = v^(k) + Σ_l C(k,l) ω^(l) × c^(k−l)
    auto& r = data.rotationDerivative[i];
    auto& c = data.comDerivative[i];
    r[0] = data.bodyPose[i].linear();
    c[0] = data.bodyPose[i] * model.body[i].com;
    for (int k = 0; k < order; ++k) {
      r[k + 1].setZero();
      c[k + 1] = linear(v[k]);
      for (int l = 0; l <= k; ++l) {
        const double b = binomial(k, l);
        const Vector3 w = angular(v[l]);
        r[k + 1].noalias() += b * skew(w) * r[k - l];
        c[k + 1] += b * w.cross(c[k - l]);
      }
    }
  }
}

}  // namespace appell::engine
