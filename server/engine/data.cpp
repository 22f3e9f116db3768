#include "engine/data.hpp"

#include <stdexcept>

namespace appell::engine {

Data::Data(const Model& model, int maxDerivative_)
    : maxDerivative(maxDerivative_),
      jointMotion(model.nq),
      chainMotion(model.nq),
      bodyPose(model.nq),
      jointTwistWorld(model.nq),
      twistDerivative(model.nq, std::vector<Vector6>(maxDerivative_)),
      velocityDerivative(model.nq, std::vector<Vector6>(maxDerivative_)),
      rotationDerivative(model.nq, std::vector<Matrix3>(maxDerivative_ + 1)),
      comDerivative(model.nq, std::vector<Vector3>(maxDerivative_ + 1)),
      energy(Eigen::VectorXd::Zero(maxDerivative_)),
      energyHighest(Eigen::VectorXd::Zero(maxDerivative_)),
      bodyEnergy(Eigen::MatrixXd::Zero(model.nq, maxDerivative_)),
      energyGradient(Eigen::MatrixXd::Zero(model.nq, maxDerivative_)),
      generalizedForce(Eigen::MatrixXd::Zero(model.nq, std::max(maxDerivative_ - 1, 1))),
      subtreeWrench(model.nq),
      bodyWrench(model.nq, std::vector<Vector6>(std::max(maxDerivative_ - 1, 1))),
      highestTwist(model.nq) {
  if (maxDerivative_ < 1) throw std::invalid_argument("Data: maxDerivative must be >= 1");
}

}  // namespace appell::engine
