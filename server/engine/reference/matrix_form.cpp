#include "engine/reference/matrix_form.hpp"

#include <stdexcept>

#include "engine/differential_matrix.hpp"
#include "engine/forward_kinematics.hpp"

namespace appell::engine {
namespace {

int power(int n, int k) {
  int p = 1;
  while (k-- > 0) p *= n;
  return p;
}

// All differential matrices of body i with `rank` indices, flattened (first index slowest).
std::vector<Matrix4> allDifferentialMatrices(const Model& model, const Data& data, int body, int rank) {
  const int n = model.nq;
  std::vector<Matrix4> out(power(n, rank));
  std::vector<int> index(rank);
  for (int flat = 0; flat < static_cast<int>(out.size()); ++flat) {
    for (int r = rank - 1, rest = flat; r >= 0; --r, rest /= n) index[r] = rest % n;
    out[flat] = differentialMatrix(model, data, body, index);
  }
  return out;
}

// t[l * |right| + r] += tr(left_l J right_rᵀ)
void accumulate(std::vector<double>& t, const std::vector<Matrix4>& left, const Matrix4& j,
                const std::vector<Matrix4>& right) {
  for (std::size_t l = 0; l < left.size(); ++l) {
    const Matrix4 lj = left[l] * j;
    for (std::size_t r = 0; r < right.size(); ++r) t[l * right.size() + r] += lj.cwiseProduct(right[r]).sum();
  }
}

// Contracts every index but the first of a rank-(vs.size()+1) tensor with the vectors vs.
Eigen::VectorXd contract(const std::vector<double>& t, int n, const std::vector<Eigen::VectorXd>& vs) {
  std::vector<double> cur = t;
  for (auto v = vs.rbegin(); v != vs.rend(); ++v) {  // the last index is fastest
    std::vector<double> next(cur.size() / n, 0.0);
    for (std::size_t a = 0; a < next.size(); ++a)
      for (int b = 0; b < n; ++b) next[a] += cur[a * n + b] * (*v)(b);
    cur.swap(next);
  }
  return Eigen::Map<const Eigen::VectorXd>(cur.data(), n);
}

}  // namespace

MatrixFormTensors matrixFormTensors(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  forwardKinematics(model, data, q);
  const int n = model.nq;
  MatrixFormTensors t;
  t.n = n;
  std::vector<double> m(power(n, 2), 0.0);
  t.V.assign(power(n, 3), 0.0);
  t.D.assign(power(n, 4), 0.0);
  t.H.assign(power(n, 4), 0.0);
  t.K.assign(power(n, 5), 0.0);
  t.N.assign(power(n, 6), 0.0);
  t.P.assign(power(n, 5), 0.0);
  for (int k = 0; k < n; ++k) {  // terms vanish unless every index is an ancestor of body k
    const Matrix4& j = model.pseudoInertia[k];
    const auto a1 = allDifferentialMatrices(model, data, k, 1);
    const auto a2 = allDifferentialMatrices(model, data, k, 2);
    const auto a3 = allDifferentialMatrices(model, data, k, 3);
    const auto a4 = allDifferentialMatrices(model, data, k, 4);
    accumulate(m, a1, j, a1);
    accumulate(t.V, a1, j, a2);
    accumulate(t.D, a2, j, a2);
    accumulate(t.H, a1, j, a3);
    accumulate(t.K, a2, j, a3);
    accumulate(t.N, a3, j, a3);
    accumulate(t.P, a1, j, a4);
  }
  t.M = Eigen::Map<const Eigen::MatrixXd>(m.data(), n, n);
  return t;
}

MatrixFormEnergies matrixFormEnergies(const MatrixFormTensors& t, const JointDerivatives& qk) {
  const int n = t.n;
  if (qk.rows() != n || qk.cols() < 5) throw std::invalid_argument("matrixFormEnergies: qk needs columns 0..4");
  const Eigen::VectorXd q1 = qk.col(1), q2 = qk.col(2), q3 = qk.col(3), q4 = qk.col(4);
  MatrixFormEnergies e;
  e.gradient.resize(n, 4);
  // ∂E^(p)/∂q^(p+1), read off eq. (5), (22), (34):
  e.gradient.col(0) = t.M * q1;
  e.gradient.col(1) = t.M * q2 + contract(t.V, n, {q1, q1});
  e.gradient.col(2) = t.M * q3 + 3 * contract(t.V, n, {q2, q1}) + contract(t.H, n, {q1, q1, q1});
  e.gradient.col(3) = t.M * q4 + 4 * contract(t.V, n, {q3, q1}) + 3 * contract(t.V, n, {q2, q2}) +
                      6 * contract(t.H, n, {q2, q1, q1}) + contract(t.P, n, {q1, q1, q1, q1});
  // The highest part is ½ xᵀMx + x·(rest of the gradient) with x = q^(p+1).
  const Eigen::VectorXd* x[] = {&q1, &q2, &q3, &q4};
  for (int p = 0; p < 4; ++p)
    e.highest[p] = x[p]->dot(e.gradient.col(p)) - 0.5 * x[p]->dot(t.M * *x[p]);
  e.energy[0] = e.highest[0];
  e.energy[1] = e.highest[1] + 0.5 * q1.dot(contract(t.D, n, {q1, q1, q1}));
  e.energy[2] = e.highest[2] + 4.5 * q2.dot(contract(t.D, n, {q1, q2, q1})) +
                3 * q2.dot(contract(t.K, n, {q1, q1, q1, q1})) + 0.5 * q1.dot(contract(t.N, n, {q1, q1, q1, q1, q1}));
  return e;
}

}  // namespace appell::engine
