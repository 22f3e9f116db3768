// Every buffer the engine's algorithms write, sized once from a Model (DESIGN.md: Model/Data).
#pragma once

#include <vector>

#include "engine/model.hpp"

namespace appell::engine {

struct Data {
  // maxDerivative: the highest time derivative of the motion (of q and of the body poses)
  // that motionDerivatives may be asked for. E^(p) needs p + 1, d^kQ/dt^k needs k + 2.
  explicit Data(const Model& model, int maxDerivative = 8);

  int maxDerivative;

  // forwardKinematics (MATH.md §1), per body / joint:
  std::vector<Eigen::Isometry3d> jointMotion;  // exp(ξ̂_j q_j)
  std::vector<Eigen::Isometry3d> chainMotion;  // G_i = ∏_{j ∈ anc(i)} exp(ξ̂_j q_j), i included
  std::vector<Eigen::Isometry3d> bodyPose;     // T_i(q) = G_i T_i(0), base frame
  std::vector<Vector6> jointTwistWorld;        // Ŷ_j = Ad(G_j) ξ_j: the joint's twist now, base frame

  // motionDerivatives (MATH.md §3), [body][k]; derivativeOrder is the K last computed.
  int derivativeOrder = -1;
  std::vector<std::vector<Vector6>> twistDerivative;     // Ŷ_j^(k), k < K
  std::vector<std::vector<Vector6>> velocityDerivative;  // V_i^(k): spatial velocity's k-th derivative, k < K
  std::vector<std::vector<Matrix3>> rotationDerivative;  // R_i^(k), k ≤ K
  std::vector<std::vector<Vector3>> comDerivative;       // c_i^(k): centre of mass in the base frame, m/s^k, k ≤ K

  // accelerationEnergies (MATH.md §5, §7, §9), orders p = 0..P:
  Eigen::VectorXd energy;           // E^(p), J/s^(2p)
  Eigen::VectorXd energyHighest;    // the part of E^(p) that contains q^(p+1) (paper eq. 21, 33, 34)
  Eigen::MatrixXd bodyEnergy;       // nq × (P+1): body i's share of E^(p)
  Eigen::MatrixXd energyGradient;   // nq × (P+1): column p = ∂E^(p)/∂q^(p+1), model order

  // generalizedForces (MATH.md §9), orders k = 0..F:
  Eigen::MatrixXd generalizedForce;  // nq × (F+1): column k = d^kQ/dt^k (N·m/s^k or N/s^k), model order

  // scratch of the recursions
  std::vector<Vector6> subtreeWrench;              // per body
  std::vector<std::vector<Vector6>> bodyWrench;    // [body][k]: k-th derivative of the body's wrench
  std::vector<Vector6> highestTwist;               // Σ_{j ∈ anc(i)} Ŷ_j q_j^(p+1)
};

}  // namespace appell::engine
