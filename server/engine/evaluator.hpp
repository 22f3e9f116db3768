// The production route: every quantity of one sample — E^(0..P) with their highest parts,
// per-body shares and ∂E^(p)/∂q^(p+1), and Q, dQ/dt, …, d^FQ/dt^F — in one fused O(n)
// pass (MATH.md §3, §5, §9), for one sample or kLanes samples side by side in SIMD lanes.
//
// It computes what motionDerivatives + accelerationEnergies + generalizedForces compute,
// by a cheaper route: joint axes are turned to a local z at construction (exp(ξ̂q) becomes
// a rotation about z), bodies are seen in their principal axes (the second moment is
// diagonal), and rotation derivatives are kept as body-frame matrices A_k = Rᵀ R^(k).
// Buffers are sized once: evaluate() does not allocate.
#pragma once

#include <Eigen/Core>
#include <cassert>
#include <memory>
#include <vector>

#include "engine/lanes.hpp"
#include "engine/model.hpp"

namespace appell::engine {

struct EvaluatorLayout;  // evaluator_layout.hpp
struct EvaluatorSensor;
template <class S>
struct EvaluatorScratch;

// What a model compiles to for the evaluator (joint axes turned to a local z, bodies in their
// principal axes), once: buildModel and attachPayload store it in Model::evaluatorLayout, and
// every evaluator of the model shares it (gravity is the evaluator's own).
std::shared_ptr<const EvaluatorLayout> compileEvaluatorLayout(const Model& model);

// A linear accelerometer fixed to a body: it reads the specific force (ẍ − g)·a of its point x
// on its measuring axis a, or ẍ·a without gravity.
struct Accelerometer {
  int body = 0;                                // the moving body it is fixed to
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // m, body frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // body frame (normalised by the evaluator)
  bool gravity = true;                         // read gravity too, as an accelerometer does
};

// What an evaluator computes besides the energies and generalized forces.
struct EvaluatorOptions {
  bool highestParts = true;                  // the parts of E^(p) that contain q^(p+1)
  bool massMatrix = false;                   // M(q) (MATH.md §6; forward_dynamics.hpp)
  std::vector<Accelerometer> accelerometers;  // their readings
};

// What one sample yields; matrices are nq × (orders + 1), in model order.
struct SampleResult {
  Eigen::VectorXd energy;           // E^(p), p = 0..P (J/s^(2p))
  Eigen::VectorXd energyHighest;    // the part of E^(p) that contains q^(p+1) (if asked for)
  Eigen::MatrixXd bodyEnergy;       // body i's share of E^(p)
  Eigen::MatrixXd energyGradient;   // ∂E^(p)/∂q^(p+1)
  Eigen::MatrixXd generalizedForce; // column k = d^kQ/dt^k, k = 0..F
  Eigen::VectorXd accelerometer;    // per accelerometer: its reading, m/s²
  Eigen::MatrixXd massMatrix;       // nq × nq: M_ij = Σ_k tr(A_ki J_k A_kjᵀ), kg·m² (if asked for)
};

class Evaluator {
 public:
  // Energies of orders 0..maxEnergyOrder and generalized forces with their derivatives
  // up to forceOrder, and what `options` asks for (SampleResult::energyHighest and
  // massMatrix are empty when not asked for). Throws std::invalid_argument for negative
  // orders, an accelerometer on an unknown body or with a zero axis.
  Evaluator(const Model& model, int maxEnergyOrder, int forceOrder = 2, const EvaluatorOptions& options = {});
  ~Evaluator();
  Evaluator(const Evaluator&) = delete;
  Evaluator& operator=(const Evaluator&) = delete;

  // K: the highest derivative of q the inputs must carry, max(P + 1, F + 2).
  int derivativeOrder() const { return derivativeOrder_; }
  bool computesMassMatrix() const { return options_.massMatrix; }
  // What it was built with: Evaluator(model, maxEnergyOrder(), forceOrder(), options()) computes the same.
  int maxEnergyOrder() const { return maxEnergyOrder_; }
  int forceOrder() const { return forceOrder_; }
  const EvaluatorOptions& options() const { return options_; }

  // One sample: qk is nq × (K+1) in model order, column k = q^(k). Its results are sample 0's.
  void evaluate(const Eigen::Ref<const Eigen::MatrixXd>& qk);

  // 1..kLanes samples at once: qk[s] as above; results are sample s's, s < count.
  void evaluateLanes(const Eigen::MatrixXd* qk, int count);

  // A sample's values per joint (model order), read where the last evaluation left them.
  class JointValues {
   public:
    JointValues(const double* first, int stride, int size) : first_(first), stride_(stride), size_(size) {}
    double operator[](int joint) const { return first_[joint * stride_]; }
    int size() const { return size_; }

   private:
    const double* first_;
    int stride_, size_;
  };
  // The last evaluation's results for `sample`, in place (valid until the next evaluation):
  // what result(sample) holds, without its copy.
  double energy(int p, int sample) const { return at(inPlace_.energy, p, sample); }
  double energyHighest(int p, int sample) const { return at(inPlace_.highest, p, sample); }
  JointValues bodyEnergy(int p, int sample) const { return joints(inPlace_.bodyEnergy, p, maxEnergyOrder_ + 1, sample); }
  JointValues energyGradient(int p, int sample) const { return joints(inPlace_.gradient, p, maxEnergyOrder_ + 1, sample); }
  JointValues generalizedForce(int k, int sample) const { return joints(inPlace_.force, k, forceOrder_ + 1, sample); }

  // Every result of `sample` as one SampleResult, copied on the first call after an evaluation.
  const SampleResult& result(int sample) const;

 private:
  template <class S, int kK, int kP, int kF>
  void run(const S* q, int stride);
  template <class S>
  void dispatch(const S* q, int stride);
  // The scratch of the last evaluation seen as doubles: value v of sample s at [v · width + s].
  struct InPlace {
    const double *energy = nullptr, *highest = nullptr, *bodyEnergy = nullptr, *gradient = nullptr, *force = nullptr,
                 *sensor = nullptr, *mass = nullptr;
    int width = 1;  // samples side by side: 1 or kLanes
  };
  template <class S>
  static InPlace inPlaceOf(const EvaluatorScratch<S>& scratch);
  double at(const double* values, int index, int sample) const { return values[index * inPlace_.width + sample]; }
  JointValues joints(const double* values, int order, int orders, int sample) const {
    return {values + order * inPlace_.width + sample, orders * inPlace_.width, nq_};
  }
  void store(int sample) const;

  int nq_, maxEnergyOrder_, forceOrder_, derivativeOrder_;
  EvaluatorOptions options_;
  std::shared_ptr<const EvaluatorLayout> layout_;  // the model's
  double gravity_[3];                               // m/s², base frame
  std::vector<EvaluatorSensor> sensors_;            // by body, then in the order given
  std::unique_ptr<EvaluatorScratch<double>> one_;
  std::unique_ptr<EvaluatorScratch<Lanes>> lanes_;
  std::vector<double> input_;       // q[k][i] of one sample
  std::vector<Lanes> inputLanes_;   // q[k][i] across lanes
  std::vector<int> sensorOrder_;    // per layout sensor: its index in the accelerometers given
  InPlace inPlace_;
  mutable SampleResult results_[kLanes];
  mutable unsigned stored_ = 0;  // bit s: results_[s] holds the last evaluation's sample s
};

}  // namespace appell::engine
