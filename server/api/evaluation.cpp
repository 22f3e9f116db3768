#include "api/evaluation.hpp"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <future>
#include <memory>
#include <system_error>
#include <nlohmann/json.hpp>

#include "api/errors.hpp"

namespace appell::api {
namespace {

bool allFinite(const engine::Evaluator::JointValues& values) {
  for (int i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i])) return false;
  return true;
}

// Every result of one sample finite, or a 422 naming the input it overflowed from. Gravity
// enters the generalized forces alone, so forces that overflow where the energies and their
// gradients do not come from gravity if it is beyond any planet's (10^100 m/s² here), else
// from the motion, as everything else does (or the masses, a payload's included).
void requireFinite(const engine::Model& model, const engine::Evaluator& evaluator, int sample, int maxOrder, double t) {
  bool energies = true, gradients = true, forces = true;
  for (int p = 0; p <= maxOrder; ++p) {
    energies = energies && std::isfinite(evaluator.energy(p, sample)) && std::isfinite(evaluator.energyHighest(p, sample)) &&
               allFinite(evaluator.bodyEnergy(p, sample));
    gradients = gradients && allFinite(evaluator.energyGradient(p, sample));
  }
  for (int k = 0; k <= kForceOrder; ++k) forces = forces && allFinite(evaluator.generalizedForce(k, sample));
  if (energies && gradients && forces) return;
  const std::string at = " is not finite at t = " + nlohmann::json(t).dump() + " s";
  const std::string what = !energies ? "the energy" : !gradients ? "the energy gradient" : "the generalized force";
  if (what == "the generalized force" && model.gravity.norm() > 1e100)
    throw ApiError(422, "non_finite_result", "/gravity", what + at + "; gravity is too large for double precision");
  throw ApiError(422, "non_finite_result", "/trajectory",
                 what + at + "; the motion (or the masses, a payload's included) is too large for double precision");
}

// `number` uninitialised matrices (columns == 0: vectors) of `rows` rows, each its own
// allocation: a copy of one prototype would write every page before the results do.
template <class Matrix>
std::vector<Matrix> uninitialised(int number, int rows, int columns = 0) {
  std::vector<Matrix> out;
  out.reserve(number);
  for (int i = 0; i < number; ++i) {
    if constexpr (Matrix::ColsAtCompileTime == 1) out.emplace_back(rows);
    else out.emplace_back(rows, columns);
  }
  return out;
}

// From this many samples on a series is computed in two halves at once.
constexpr int kSamplesInTwoHalves = 2048;

// Samples [from, to) of every series of `s` (sized for all samples), kLanes per engine call;
// from is a multiple of kLanes. It stops early, its part unfinished, once `failed` is set.
void evaluateSamples(const engine::Model& model, const SampledTrajectory& trajectory, engine::Evaluator& evaluator,
                     int maxOrder, int from, int to, const ClientGone& clientGone, const std::atomic<bool>& failed,
                     Series& s) {
  const int n = model.dof, links = model.nq;
  const int order = derivativeOrderFor(maxOrder);  // K
  assert(evaluator.derivativeOrder() == order);
  const bool withMass = evaluator.computesMassMatrix();
  Eigen::MatrixXd mass(n, n);
  // kLanes samples per engine call (SIMD lanes), the joints in model order.
  std::vector<Eigen::MatrixXd> qk(engine::kLanes, Eigen::MatrixXd(links, order + 1));
  Eigen::MatrixXd user(n, order + 1);  // one sample of the coordinates
  constexpr int kSamplesBetweenChecks = 4096;
  for (int first = from; first < to; first += engine::kLanes) {
    if (failed) return;
    if (clientGone && first % kSamplesBetweenChecks == 0 && first > 0 && clientGone())
      throw ApiError(499, "client_gone", "", "the client closed its connection before the response was ready");
    const int lanes = std::min(engine::kLanes, to - first);
    for (int l = 0; l < lanes; ++l) {
      const int j = first + l;
      trajectory.motion->derivativesInto(trajectory.time[j], order, user);
      for (int k = 0; k <= order; ++k) {
        s.motion[k].row(j) = user.col(k).transpose();
        engine::toJointValues(model, user.col(k), k, qk[l].col(k));
      }
    }
    evaluator.evaluateLanes(qk.data(), lanes);
    for (int l = 0; l < lanes; ++l) {
      const int j = first + l;
      const double t = trajectory.time[j];
      requireFinite(model, evaluator, l, maxOrder, t);
      for (int p = 0; p <= maxOrder; ++p) {
        s.energy[p](j) = evaluator.energy(p, l);
        s.highest[p](j) = evaluator.energyHighest(p, l);
        engine::toDocumentOrder(model, evaluator.bodyEnergy(p, l), s.byLink[p].row(j));
        engine::toCoordinateForces(model, evaluator.energyGradient(p, l), s.gradient[p].row(j));
      }
      for (int k = 0; k <= kForceOrder; ++k)
        engine::toCoordinateForces(model, evaluator.generalizedForce(k, l), s.force[k].row(j));
      if (!withMass) continue;
      // ∂E^(p)/∂q^(p+1) = M q^(p+1) + (the rest): the rest is the paper's V, D, H, K, N terms contracted.
      engine::toCoordinateMatrix(model, evaluator.result(l).massMatrix, mass);
      s.massMatrix.col(j) = mass.reshaped();
      for (int p = 0; p <= maxOrder; ++p)
        s.equationTerms[p].row(j) = s.gradient[p].row(j) - (mass * s.motion[p + 1].row(j).transpose()).transpose();
    }
  }
}

}  // namespace

int derivativeOrderFor(int maxOrder) { return std::max(maxOrder + 1, kForceOrder + 2); }

Series evaluateSeries(const engine::Model& model, const SampledTrajectory& trajectory, engine::Evaluator& evaluator,
                      int maxOrder, const ClientGone& clientGone) {
  const int n = model.dof, links = model.nq;
  const int count = static_cast<int>(trajectory.time.size());
  const int order = derivativeOrderFor(maxOrder);  // K
  Series s;
  s.motion = uninitialised<Eigen::MatrixXd>(order + 1, count, n);
  s.energy = uninitialised<Eigen::VectorXd>(maxOrder + 1, count);
  s.highest = uninitialised<Eigen::VectorXd>(maxOrder + 1, count);
  s.byLink = uninitialised<Eigen::MatrixXd>(maxOrder + 1, count, links);
  s.gradient = uninitialised<Eigen::MatrixXd>(maxOrder + 1, count, n);
  s.force = uninitialised<Eigen::MatrixXd>(kForceOrder + 1, count, n);
  if (evaluator.computesMassMatrix()) {
    s.massMatrix.resize(n * n, count);
    s.equationTerms = uninitialised<Eigen::MatrixXd>(maxOrder + 1, count, n);
  }
  // A long series in two halves at once, the second by an evaluator of its own. They part at a
  // multiple of kLanes, so the samples meet the engine in the groups one pass makes: the same bits.
  // A half that throws stops the other at its next group of samples.
  const int half = count >= kSamplesInTwoHalves ? (count / 2 + engine::kLanes - 1) / engine::kLanes * engine::kLanes : count;
  std::atomic<bool> failed = false;
  const auto part = [&](engine::Evaluator& by, int from, int to) {
    try {
      evaluateSamples(model, trajectory, by, maxOrder, from, to, clientGone, failed, s);
    } catch (...) {
      failed = true;
      throw;
    }
  };
  std::unique_ptr<engine::Evaluator> twin;
  std::future<void> second;
  if (half < count) {
    twin = std::make_unique<engine::Evaluator>(model, evaluator.maxEnergyOrder(), evaluator.forceOrder(), evaluator.options());
    try {
      second = std::async(std::launch::async, [&part, &by = *twin, half, count] { part(by, half, count); });
    } catch (const std::system_error&) {  // no thread to be had: one pass
    }
  }
  // The first half's error is the earlier one; the second half's is rethrown by get().
  part(evaluator, 0, second.valid() ? half : count);
  if (second.valid()) second.get();
  return s;
}

}  // namespace appell::api
