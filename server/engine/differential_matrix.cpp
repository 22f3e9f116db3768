#include "engine/differential_matrix.hpp"

#include <algorithm>
#include <stdexcept>
#include <vector>

#include "engine/forward_kinematics.hpp"
#include "engine/spatial.hpp"

namespace appell::engine {

Matrix4 differentialMatrix(const Model& model, const Data& data, int body, std::span<const int> joints) {
  if (body < 0 || body >= model.nq) throw std::invalid_argument("differentialMatrix: no such body");
  std::vector<int> sorted(joints.begin(), joints.end());
  for (int j : sorted) {
    if (j < 0 || j >= model.nq) throw std::invalid_argument("differentialMatrix: no such joint");
    if (!isAncestor(model, j, body)) return Matrix4::Zero();
  }
  // Ancestors of one body are ordered along its chain by their (topological) index.
  std::sort(sorted.begin(), sorted.end());
  Matrix4 a = data.bodyPose[body].matrix();
  for (auto j = sorted.rbegin(); j != sorted.rend(); ++j) a = twistMatrix(data.jointTwistWorld[*j]) * a;
  return a;
}

}  // namespace appell::engine
