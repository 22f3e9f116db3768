#include "engine/forward_kinematics.hpp"

#include <stdexcept>

#include "engine/spatial.hpp"

namespace appell::engine {

const std::vector<Eigen::Isometry3d>& forwardKinematics(const Model& model, Data& data,
                                                        const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (q.size() != model.nq) throw std::invalid_argument("forwardKinematics: q has the wrong size");
  for (int i = 0; i < model.nq; ++i) {
    data.jointMotion[i] = screwMotion(model.jointType[i], model.jointTwist[i], q[i]);
    const int parent = model.parent[i];
    // G_i = G_parent exp(ξ̂_i q_i);  T_i(q) = G_i T_i(0)
    data.chainMotion[i] = parent < 0 ? data.jointMotion[i] : data.chainMotion[parent] * data.jointMotion[i];
    data.bodyPose[i] = data.chainMotion[i] * model.pose0[i];
    // Ŷ_i = G_parent ξ̂_i G_parent⁻¹ = G_i ξ̂_i G_i⁻¹ (exp(ξ̂ q) commutes with ξ̂)
    data.jointTwistWorld[i] = adjoint(data.chainMotion[i], model.jointTwist[i]);
  }
  return data.bodyPose;
}

bool isAncestor(const Model& model, int j, int i) {
  for (int k = i; k >= 0; k = model.parent[k])
    if (k == j) return true;
  return false;
}

}  // namespace appell::engine
