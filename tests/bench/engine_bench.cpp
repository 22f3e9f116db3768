// Engine speed, nanoseconds per sample, against Orocos KDL's recursive Newton–Euler
// (ChainIdSolver_RNE, torques only) on the chain kdl_parser builds from the same URDF, in
// the same run. A full evaluation is E^(0..3) with per-body shares and ∂E^(p)/∂q^(p+1), and
// Q, dQ/dt, d²Q/dt²; "+HighestParts" adds the parts of E^(p) that contain q^(p+1). After the
// runs a table prints each route's time over KDL's (the least of the repetitions).
// Run: build/tests/appell_bench --benchmark_repetitions=5  (Google Benchmark flags apply)
#include <benchmark/benchmark.h>

#include <cstdio>
#include <fstream>
#include <kdl/chain.hpp>
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <map>
#include <random>
#include <sstream>

#include "engine/reference/acceleration_energy.hpp"
#include "engine/evaluator.hpp"
#include "engine/forward_dynamics.hpp"
#include "engine/reference/generalized_forces.hpp"
#include "engine/reference/matrix_form.hpp"
#include "engine/reference/trace_form.hpp"
#include "model/urdf_loader.hpp"
#include "support/robots.hpp"

namespace {

using namespace appell;

constexpr int kEnergyOrder = 3;
constexpr int kForceOrder = 2;
constexpr int kDerivatives = 4;  // q .. q'''' for E^(3) and d²Q/dt²
constexpr int kStates = 64;      // distinct states cycled through, so no branch learns one input

struct Robot {
  std::string name, urdf, root, tip;
  engine::Model model;
  std::vector<Eigen::MatrixXd> states;  // nq × (K+1), model order
};

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

Robot makeRobot(std::string name, std::string urdf, std::string root, std::string tip) {
  Robot r{std::move(name), std::move(urdf), std::move(root), std::move(tip), {}, {}};
  r.model = model::loadUrdf(r.urdf);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int s = 0; s < kStates; ++s) {
    Eigen::MatrixXd qk(r.model.nq, kDerivatives + 1);
    for (auto& x : qk.reshaped()) x = u(rng);
    r.states.push_back(qk);
  }
  return r;
}

const Robot& robot(const std::string& name) {
  static const std::map<std::string, Robot> robots = [] {
    std::map<std::string, Robot> m;
    m.emplace("fanuc_lrmate200ic5h",
              makeRobot("fanuc_lrmate200ic5h",
                        readFile(APPELL_SOURCE_DIR "/models/fanuc_lrmate200ic5h/fanuc_lrmate200ic5h.urdf"),
                        "base_link", "flange"));
    for (int n : {7, 15, 30, 60}) {
      const std::string chain = test::numbered("chain", n);
      m.emplace(chain, makeRobot(chain, test::randomChainUrdf(n, 3), "base", test::numbered("l", n)));
    }
    return m;
  }();
  return robots.at(name);
}

// One sample per call; with highestParts also the parts of E^(p) that contain q^(p+1).
void BM_FullEvaluation(benchmark::State& state, const std::string& name, bool highestParts) {
  const Robot& r = robot(name);
  engine::EvaluatorOptions options;
  options.highestParts = highestParts;
  engine::Evaluator evaluator(r.model, kEnergyOrder, kForceOrder, options);
  int s = 0;
  for (auto _ : state) {
    evaluator.evaluate(r.states[s++ % kStates]);
    benchmark::DoNotOptimize(evaluator.generalizedForce(0, 0)[0]);  // read in place
  }
}

// kLanes samples per call, highest parts included (the path an energy request runs); time per sample.
void BM_FullEvaluationBatch(benchmark::State& state, const std::string& name) {
  const Robot& r = robot(name);
  engine::Evaluator evaluator(r.model, kEnergyOrder, kForceOrder);
  int s = 0;
  for (auto _ : state) {
    evaluator.evaluateLanes(&r.states[s], engine::kLanes);
    s = (s + engine::kLanes) % kStates;
    benchmark::DoNotOptimize(evaluator.generalizedForce(0, engine::kLanes - 1)[0]);  // read in place
  }
  state.SetItemsProcessed(state.iterations() * engine::kLanes);
}

// One reference route per iteration: motionDerivatives into Data, then `route(model, data, qk)`.
template <class Route>
void timeOnData(benchmark::State& state, const std::string& name, Route route) {
  const Robot& r = robot(name);
  engine::Data data(r.model, kDerivatives);
  int s = 0;
  for (auto _ : state) {
    const Eigen::MatrixXd& qk = r.states[s++ % kStates];
    engine::motionDerivatives(r.model, data, qk);
    route(r.model, data, qk);
  }
}

// The world-frame recursion on Data (motionDerivatives, accelerationEnergies, generalizedForces).
void BM_WorldRecursion(benchmark::State& state, const std::string& name) {
  timeOnData(state, name, [](const engine::Model& model, engine::Data& data, const Eigen::MatrixXd& qk) {
    engine::accelerationEnergies(model, data, qk, kEnergyOrder);
    engine::generalizedForces(model, data, kForceOrder);
    benchmark::DoNotOptimize(data.generalizedForce.data());
  });
}

// The paper's tensor form (MATH.md §6): M, V, D, H, K, N and the energies from them.
void BM_MatrixForm(benchmark::State& state, const std::string& name) {
  timeOnData(state, name, [](const engine::Model& model, engine::Data& data, const Eigen::MatrixXd& qk) {
    benchmark::DoNotOptimize(engine::matrixFormEnergies(engine::matrixFormTensors(model, data, qk.col(0)), qk).energy);
  });
}

// Faà di Bruno sums over differential matrices, traces with the pseudo-inertias (MATH.md §3).
void BM_TraceForm(benchmark::State& state, const std::string& name) {
  timeOnData(state, name, [](const engine::Model& model, engine::Data& data, const Eigen::MatrixXd& qk) {
    for (int p = 0; p <= kEnergyOrder; ++p)
      benchmark::DoNotOptimize(engine::traceFormEnergy(model, data, qk, p).energy);
    benchmark::DoNotOptimize(engine::traceFormGeneralizedForce(model, data, qk).data());
  });
}

// One CartToJnt of a KDL chain solver per iteration, on the states' columns 0, 1, 2: (q, q̇, q̈)
// for ChainIdSolver_RNE, (q, q̇, τ) for ChainFdSolver_RNE (the two take the same arguments).
template <class Solver>
void timeKdlSolver(benchmark::State& state, const std::string& name) {
  const Robot& r = robot(name);
  KDL::Tree tree;
  KDL::Chain chain;
  if (!kdl_parser::treeFromString(r.urdf, tree) || !tree.getChain(r.root, r.tip, chain)) {
    state.SkipWithError("kdl_parser could not build the chain");
    return;
  }
  const Eigen::Vector3d& g = r.model.gravity;
  Solver solver(chain, KDL::Vector(g.x(), g.y(), g.z()));
  const unsigned n = chain.getNrOfJoints();
  const KDL::Wrenches external(chain.getNrOfSegments(), KDL::Wrench::Zero());
  std::vector<KDL::JntArray> q(kStates, KDL::JntArray(n)), qd = q, third = q;
  for (int s = 0; s < kStates; ++s) {
    q[s].data = r.states[s].col(0);
    qd[s].data = r.states[s].col(1);
    third[s].data = r.states[s].col(2);
  }
  KDL::JntArray out(n);
  int s = 0;
  for (auto _ : state) {
    solver.CartToJnt(q[s], qd[s], third[s], external, out);
    s = (s + 1) % kStates;
    benchmark::DoNotOptimize(out.data.data());
  }
}

// KDL's inverse dynamics: the baseline of every ratio.
void BM_KdlRne(benchmark::State& state, const std::string& name) { timeKdlSolver<KDL::ChainIdSolver_RNE>(state, name); }

// One solve of u^(p+1) = M⁻¹(d^(p−1)τ/dt^(p−1) − b_p) (forward_dynamics.hpp) per iteration.
void BM_ForwardDynamics(benchmark::State& state, const std::string& name, int order) {
  const Robot& r = robot(name);
  engine::ForwardDynamics dynamics(r.model, order);
  int s = 0;
  for (auto _ : state) {
    const Eigen::MatrixXd& qk = r.states[s++ % kStates];
    benchmark::DoNotOptimize(dynamics.solve(qk.leftCols(order + 1), qk.col(order + 1)).data());
  }
}

// KDL's forward dynamics (ChainFdSolver_RNE: its mass matrix, RNE bias and an LDL solve), for comparison.
void BM_KdlForwardDynamics(benchmark::State& state, const std::string& name) {
  timeKdlSolver<KDL::ChainFdSolver_RNE>(state, name);
}

const char* const kRobots[] = {"fanuc_lrmate200ic5h", "chain7", "chain15", "chain30", "chain60"};

// Reference routes only where they finish: the tensor form grows as n⁶, the trace form as n⁴.
void registerBenchmarks() {
  for (const std::string name : kRobots) {
    benchmark::RegisterBenchmark(("BM_KdlRne/" + name).c_str(), BM_KdlRne, name);
    benchmark::RegisterBenchmark(("BM_FullEvaluation/" + name).c_str(), BM_FullEvaluation, name, false);
    benchmark::RegisterBenchmark(("BM_FullEvaluationWithHighest/" + name).c_str(), BM_FullEvaluation, name, true);
    benchmark::RegisterBenchmark(("BM_FullEvaluationBatch/" + name).c_str(), BM_FullEvaluationBatch, name);
    benchmark::RegisterBenchmark(("BM_WorldRecursion/" + name).c_str(), BM_WorldRecursion, name);
    for (int order = 1; order <= 3; ++order)
      benchmark::RegisterBenchmark(("BM_ForwardDynamics/" + std::to_string(order) + "/" + name).c_str(),
                                   BM_ForwardDynamics, name, order);
    benchmark::RegisterBenchmark(("BM_KdlForwardDynamics/" + name).c_str(), BM_KdlForwardDynamics, name);
    if (name == "fanuc_lrmate200ic5h" || name == "chain7") {
      benchmark::RegisterBenchmark(("BM_MatrixForm/" + name).c_str(), BM_MatrixForm, name)
          ->Unit(benchmark::kMicrosecond);
      benchmark::RegisterBenchmark(("BM_TraceForm/" + name).c_str(), BM_TraceForm, name)
          ->Unit(benchmark::kMicrosecond);
    }
  }
}

// Keeps each benchmark's time per sample (ns) for the ratio table: the least over repetitions
// (--benchmark_repetitions=N), the run least disturbed by the rest of the machine.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  std::map<std::string, double> nsPerSample;
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.error_occurred || run.run_type != Run::RT_Iteration) continue;
      double ns = run.GetAdjustedCPUTime() * 1e9 / benchmark::GetTimeUnitMultiplier(run.time_unit);
      if (run.run_name.function_name.rfind("BM_FullEvaluationBatch/", 0) == 0) ns /= engine::kLanes;
      const auto [it, added] = nsPerSample.emplace(run.run_name.function_name, ns);
      if (!added) it->second = std::min(it->second, ns);
    }
  }
};

void printRatios(const std::map<std::string, double>& ns) {
  auto get = [&](const std::string& key) {
    const auto it = ns.find(key);
    return it == ns.end() ? -1.0 : it->second;
  };
  std::printf("\nns per sample (CPU time) and ratio to BM_KdlRne on the same robot, this run:\n");
  std::printf("%-20s %8s %18s %18s %18s %18s %18s %18s\n", "robot", "KdlRne", "FullEvaluation", "+HighestParts",
              "Batch(lanes)", "WorldRecursion", "MatrixForm", "TraceForm");
  for (const std::string name : kRobots) {
    const double kdl = get("BM_KdlRne/" + name);
    if (kdl <= 0) continue;
    std::printf("%-20s %8.0f", name.c_str(), kdl);
    for (const char* route : {"BM_FullEvaluation/", "BM_FullEvaluationWithHighest/", "BM_FullEvaluationBatch/",
                              "BM_WorldRecursion/",
                              "BM_MatrixForm/", "BM_TraceForm/"}) {
      const double t = get(route + name);
      if (t < 0)
        std::printf(" %18s", "-");
      else
        std::printf(" %9.0f (%5.2fx)", t, t / kdl);
    }
    std::printf("\n");
  }
  std::printf("\nforward dynamics, ns per solve and ratio to BM_KdlRne (one inverse-dynamics call), this run:\n");
  std::printf("%-20s %8s %18s %18s %18s %18s\n", "robot", "KdlRne", "order 1", "order 2", "order 3", "KDL FdSolver");
  for (const std::string name : kRobots) {
    const double kdl = get("BM_KdlRne/" + name);
    if (kdl <= 0 || get("BM_ForwardDynamics/1/" + name) < 0) continue;
    std::printf("%-20s %8.0f", name.c_str(), kdl);
    for (const std::string route : {"BM_ForwardDynamics/1/", "BM_ForwardDynamics/2/", "BM_ForwardDynamics/3/",
                                    "BM_KdlForwardDynamics/"}) {
      const double t = get(route + name);
      if (t < 0)
        std::printf(" %18s", "-");
      else
        std::printf(" %9.0f (%5.2fx)", t, t / kdl);
    }
    std::printf("\n");
  }
  const double c30 = get("BM_FullEvaluation/chain30"), c60 = get("BM_FullEvaluation/chain60");
  if (c30 > 0 && c60 > 0) std::printf("growth: FullEvaluation chain60 / chain30 = %.2f\n", c60 / c30);
}

}  // namespace

int main(int argc, char** argv) {
  registerBenchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  printRatios(reporter.nsPerSample);
  benchmark::Shutdown();
  return 0;
}
