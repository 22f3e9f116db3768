#include "engine/evaluator.hpp"

#include <Eigen/Eigenvalues>
#include <stdexcept>

#include "engine/evaluator_layout.hpp"
#include "engine/spatial.hpp"

namespace appell::engine {
namespace {

void toArray(const Matrix3& m, double (&out)[3][3]) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out[r][c] = m(r, c);
}
void toArray(const Vector3& v, double (&out)[3]) {
  for (int r = 0; r < 3; ++r) out[r] = v(r);
}

// A frame whose z axis is `axis` (unit), the x axis any unit vector orthogonal to it.
Matrix3 frameWithZAlong(const Vector3& axis) {
  const Vector3 helper = std::abs(axis.x()) < 0.9 ? Vector3::UnitX() : Vector3::UnitY();
  const Vector3 x = (helper - helper.dot(axis) * axis).normalized();
  Matrix3 r;
  r << x, axis.cross(x), axis;
  return r;
}

}  // namespace

std::shared_ptr<const EvaluatorLayout> compileEvaluatorLayout(const Model& model) {
  auto layout = std::make_shared<EvaluatorLayout>();
  std::vector<Eigen::Isometry3d> jointFrame(model.nq);  // F_i, base frame, q = 0
  for (int i = 0; i < model.nq; ++i) {
    EvaluatorLayout::Body body;
    body.parent = model.parent[i];
    body.revolute = model.jointType[i] == JointType::kRevolute;
    const Vector6& xi = model.jointTwist[i];
    Eigen::Isometry3d& f = jointFrame[i];
    f = Eigen::Isometry3d::Identity();
    if (body.revolute) {
      const Vector3 axis = angular(xi);
      f.linear() = frameWithZAlong(axis);
      f.translation() = axis.cross(linear(xi));  // the point of the axis nearest the origin
    } else {
      f.linear() = frameWithZAlong(linear(xi));
      f.translation() = model.pose0[i].translation();
    }
    const Eigen::Isometry3d local =
        body.parent < 0 ? f : Eigen::Isometry3d(jointFrame[body.parent].inverse() * f);
    toArray(local.linear(), body.jointRotation);
    toArray(local.translation(), body.jointOffset);
    const Eigen::Isometry3d bodyInJoint = f.inverse() * model.pose0[i];
    toArray(bodyInJoint.linear(), body.bodyRotation);
    toArray(bodyInJoint.translation(), body.bodyOffset);
    toArray(bodyInJoint * model.body[i].com, body.com);
    const Eigen::SelfAdjointEigenSolver<Matrix3> principal(model.secondMoment[i]);
    Matrix3 axes = principal.eigenvectors();
    if (axes.determinant() < 0) axes.col(2) = -axes.col(2);  // a rotation: R (u × v) = R u × R v
    toArray(bodyInJoint.linear() * axes, body.principal);
    toArray(principal.eigenvalues(), body.sigma);
    for (int j = 0; j < 3; ++j) body.inertia[j] = principal.eigenvalues().sum() - body.sigma[j];  // I = tr(Σ) 𝟙 − Σ
    body.mass = model.body[i].mass;
    layout->bodies.push_back(body);
  }
  return layout;
}

Evaluator::Evaluator(const Model& model, int maxEnergyOrder, int forceOrder, const EvaluatorOptions& options)
    : nq_(model.nq),
      maxEnergyOrder_(maxEnergyOrder),
      forceOrder_(forceOrder),
      options_(options) {
  const std::vector<Accelerometer>& accelerometers = options.accelerometers;
  if (maxEnergyOrder < 0 || forceOrder < 0) throw std::invalid_argument("Evaluator: orders must be >= 0");
  for (const Accelerometer& a : accelerometers) {
    if (a.body < 0 || a.body >= nq_) throw std::invalid_argument("Evaluator: an accelerometer's body is not a moving body");
    if (!(a.axis.norm() > 0)) throw std::invalid_argument("Evaluator: an accelerometer's axis is zero");
  }
  derivativeOrder_ = std::max(maxEnergyOrder + 1, forceOrder + 2);
  if (derivativeOrder_ > kMaxDerivativeOrder) throw std::invalid_argument("Evaluator: orders too high");

  layout_ = model.evaluatorLayout != nullptr ? model.evaluatorLayout : compileEvaluatorLayout(model);
  toArray(model.gravity, gravity_);
  // Accelerometers in their bodies' principal frames: s = Pᵀ (point − c), a = Pᵀ axis (joint-frame P, c).
  for (int i = 0; i < nq_; ++i) {
    const EvaluatorLayout::Body& body = layout_->bodies[i];
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> principal(&body.principal[0][0]),
        bodyRotation(&body.bodyRotation[0][0]);
    const Eigen::Map<const Vector3> com(body.com), bodyOffset(body.bodyOffset);
    for (std::size_t k = 0; k < accelerometers.size(); ++k) {
      const Accelerometer& a = accelerometers[k];
      if (a.body != i) continue;
      EvaluatorSensor sensor;
      sensor.body = i;
      sensor.gravity = a.gravity;
      toArray(Vector3(principal.transpose() * (bodyRotation * a.point + bodyOffset - com)), sensor.offset);
      toArray(Vector3(principal.transpose() * bodyRotation * a.axis.stableNormalized()), sensor.axis);
      sensors_.push_back(sensor);
      sensorOrder_.push_back(static_cast<int>(k));
    }
  }

  const int energies = maxEnergyOrder + 1, forces = forceOrder + 1;
  const int sensors = static_cast<int>(accelerometers.size());
  one_ = std::make_unique<EvaluatorScratch<double>>(nq_, derivativeOrder_, energies, forces, sensors, options_.massMatrix);
  lanes_ = std::make_unique<EvaluatorScratch<Lanes>>(nq_, derivativeOrder_, energies, forces, sensors, options_.massMatrix);
  input_.resize(nq_ * (derivativeOrder_ + 1));
  inputLanes_.resize(nq_ * (derivativeOrder_ + 1));
  for (SampleResult& r : results_) {
    r.energy = Eigen::VectorXd::Zero(energies);
    r.energyHighest = options_.highestParts ? r.energy : Eigen::VectorXd();
    r.bodyEnergy = Eigen::MatrixXd::Zero(nq_, energies);
    r.energyGradient = r.bodyEnergy;
    r.generalizedForce = Eigen::MatrixXd::Zero(nq_, forces);
    r.accelerometer = Eigen::VectorXd::Zero(sensors);
    if (options_.massMatrix) r.massMatrix = Eigen::MatrixXd::Zero(nq_, nq_);
  }
}

Evaluator::~Evaluator() = default;

void Evaluator::evaluate(const Eigen::Ref<const Eigen::MatrixXd>& qk) {
  if (qk.rows() != nq_ || qk.cols() < derivativeOrder_ + 1)
    throw std::invalid_argument("Evaluator::evaluate: qk must be nq × (K+1)");
  if (qk.outerStride() == nq_) {  // contiguous columns: read in place
    dispatch(qk.data(), nq_);
  } else {
    for (int k = 0; k <= derivativeOrder_; ++k)
      for (int i = 0; i < nq_; ++i) input_[k * nq_ + i] = qk(i, k);
    dispatch(input_.data(), nq_);
  }
  inPlace_ = inPlaceOf(*one_);
  stored_ = 0;
}

void Evaluator::evaluateLanes(const Eigen::MatrixXd* qk, int count) {
  if (count < 1 || count > kLanes) throw std::invalid_argument("Evaluator::evaluateLanes: 1..kLanes samples");
  const double* sample[kLanes];
  for (int l = 0; l < kLanes; ++l) {
    const Eigen::MatrixXd& m = qk[std::min(l, count - 1)];  // idle lanes repeat the last sample
    if (m.rows() != nq_ || m.cols() < derivativeOrder_ + 1)
      throw std::invalid_argument("Evaluator::evaluateLanes: qk must be nq × (K+1)");
    sample[l] = m.data();
  }
  // Each input register built whole and stored once: filled lane by lane in memory, it would
  // be read back before the lane stores retire (a store-forwarding stall per register).
  for (int j = 0; j < (derivativeOrder_ + 1) * nq_; ++j) {  // j = k · nq + i, column-major as qk
    Lanes x;
    for (int l = 0; l < kLanes; ++l) x[l] = sample[l][j];
    inputLanes_[j] = x;
  }
  dispatch(inputLanes_.data(), nq_);
  inPlace_ = inPlaceOf(*lanes_);
  stored_ = 0;
}

template <class S>
Evaluator::InPlace Evaluator::inPlaceOf(const EvaluatorScratch<S>& s) {
  // Lanes hold their doubles side by side (GCC's vector types may be read through their element type).
  const auto doubles = [](const std::vector<S>& v) { return reinterpret_cast<const double*>(v.data()); };
  return {doubles(s.energy), doubles(s.highest), doubles(s.bodyEnergy), doubles(s.gradient), doubles(s.force),
          doubles(s.sensor), doubles(s.mass), static_cast<int>(sizeof(S) / sizeof(double))};
}

const SampleResult& Evaluator::result(int sample) const {
  assert(sample >= 0 && sample < kLanes);
  if (inPlace_.energy != nullptr && sample < inPlace_.width && !(stored_ >> sample & 1u)) {
    store(sample);
    stored_ |= 1u << sample;
  }
  return results_[sample];
}

void Evaluator::store(int l) const {
  SampleResult& r = results_[l];
  for (int p = 0; p <= maxEnergyOrder_; ++p) {
    r.energy(p) = energy(p, l);
    if (options_.highestParts) r.energyHighest(p) = energyHighest(p, l);
    const JointValues shares = bodyEnergy(p, l), gradient = energyGradient(p, l);
    for (int i = 0; i < nq_; ++i) {
      r.bodyEnergy(i, p) = shares[i];
      r.energyGradient(i, p) = gradient[i];
    }
  }
  for (int k = 0; k <= forceOrder_; ++k) {
    const JointValues force = generalizedForce(k, l);
    for (int i = 0; i < nq_; ++i) r.generalizedForce(i, k) = force[i];
  }
  for (std::size_t k = 0; k < sensorOrder_.size(); ++k)
    r.accelerometer(sensorOrder_[k]) = at(inPlace_.sensor, static_cast<int>(k), l);
  if (options_.massMatrix)
    for (int i = 0; i < nq_; ++i)
      for (int j = 0; j < nq_; ++j) r.massMatrix(i, j) = at(inPlace_.mass, i * nq_ + j, l);
}

}  // namespace appell::engine
