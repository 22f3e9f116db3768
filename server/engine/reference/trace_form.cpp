#include "engine/reference/trace_form.hpp"

#include <functional>
#include <stdexcept>

#include "engine/differential_matrix.hpp"
#include "engine/forward_kinematics.hpp"

namespace appell::engine {
namespace {

double factorial(int n) { return n <= 1 ? 1.0 : n * factorial(n - 1); }

// Calls visit(parts, count) for every integer partition of k (parts non-increasing), with
// count = k! / (Π parts! Π multiplicities!) the number of set partitions of that shape.
void forEachPartition(int k, const std::function<void(const std::vector<int>&, double)>& visit) {
  std::vector<int> parts;
  std::function<void(int, int)> rec = [&](int rest, int largest) {
    if (rest == 0) {
      double count = factorial(k);
      for (std::size_t a = 0; a < parts.size();) {
        std::size_t b = a;
        while (b < parts.size() && parts[b] == parts[a]) count /= factorial(parts[b++]);
        count /= factorial(static_cast<int>(b - a));
        a = b;
      }
      visit(parts, count);
      return;
    }
    for (int part = std::min(rest, largest); part >= 1; --part) {
      parts.push_back(part);
      rec(rest - part, part);
      parts.pop_back();
    }
  };
  rec(k, k);
}

std::vector<int> ancestorsOf(const Model& model, int i) {
  std::vector<int> chain;
  for (int j = i; j >= 0; j = model.parent[j]) chain.insert(chain.begin(), j);
  return chain;
}

Matrix4 gravityMatrix(const Vector3& g) {
  Matrix4 m = Matrix4::Zero();
  m.topRightCorner<3, 1>() = g;
  return m;
}

double traceProduct(const Matrix4& a, const Matrix4& j, const Matrix4& b) { return (a * j).cwiseProduct(b).sum(); }

}  // namespace

std::vector<Matrix4> traceFormPoseDerivative(const Model& model, Data& data, const JointDerivatives& qk, int k) {
  if (qk.rows() != model.nq || k < 1 || qk.cols() <= k)
    throw std::invalid_argument("traceFormPoseDerivative: qk needs columns 0..k");
  forwardKinematics(model, data, qk.col(0));
  std::vector<Matrix4> result(model.nq, Matrix4::Zero());
  for (int i = 0; i < model.nq; ++i) {
    const std::vector<int> chain = ancestorsOf(model, i);
    const int depth = static_cast<int>(chain.size());
    forEachPartition(k, [&](const std::vector<int>& parts, double count) {
      const int m = static_cast<int>(parts.size());
      std::vector<int> digit(m, 0), joints(m);
      // Σ over all m-tuples of ancestors (an odometer over depth^m tuples).
      for (bool more = true; more;) {
        double weight = count;
        for (int r = 0; r < m; ++r) {
          joints[r] = chain[digit[r]];
          weight *= qk(joints[r], parts[r]);
        }
        if (weight != 0) result[i] += weight * differentialMatrix(model, data, i, joints);
        int r = 0;
        while (r < m && ++digit[r] == depth) digit[r++] = 0;
        more = r < m;
      }
    });
  }
  return result;
}

TraceFormEnergy traceFormEnergy(const Model& model, Data& data, const JointDerivatives& qk, int p) {
  const std::vector<Matrix4> t = traceFormPoseDerivative(model, data, qk, p + 1);
  Eigen::MatrixXd rest = qk;
  rest.col(p + 1).setZero();
  const std::vector<Matrix4> tRest = traceFormPoseDerivative(model, data, rest, p + 1);

  TraceFormEnergy out;
  out.bodyEnergy = Eigen::VectorXd::Zero(model.nq);
  out.gradient = Eigen::VectorXd::Zero(model.nq);
  double restEnergy = 0;
  for (int i = 0; i < model.nq; ++i) {
    const Matrix4& j = model.pseudoInertia[i];
    out.bodyEnergy(i) = 0.5 * traceProduct(t[i], j, t[i]);
    restEnergy += 0.5 * traceProduct(tRest[i], j, tRest[i]);
    for (int joint = 0; joint < model.nq; ++joint) {
      const int index[] = {joint};
      out.gradient(joint) += traceProduct(differentialMatrix(model, data, i, index), j, t[i]);
    }
  }
  out.energy = out.bodyEnergy.sum();
  out.highest = out.energy - restEnergy;
  return out;
}

Eigen::VectorXd traceFormGeneralizedForce(const Model& model, Data& data, const JointDerivatives& qk) {
  const std::vector<Matrix4> tdd = traceFormPoseDerivative(model, data, qk, 2);
  const Matrix4 g = gravityMatrix(model.gravity);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq);
  for (int i = 0; i < model.nq; ++i)
    for (int joint = 0; joint < model.nq; ++joint) {
      const int index[] = {joint};
      q(joint) += traceProduct(differentialMatrix(model, data, i, index), model.pseudoInertia[i], tdd[i] - g);
    }
  return q;
}

}  // namespace appell::engine
