// Google Benchmark of one v1 energy request: the seed's experiment at 10,001 samples with
// every series (and one request with duration tuning, a simulation, motion design). engine: the
// evaluation alone (evaluateSeries); encoding: the response text of an evaluated request, piece
// by piece as POST /api/v1/energy and `appell energy` send it (EnergyTextStream); total: request
// to text the same way; cbor_encoding and cbor_total the same for CBOR; numbers_only the
// response's numbers formatted with nothing around them. The tree route (a nlohmann::json
// document, then dump) is kept for comparison.
#include <benchmark/benchmark.h>

#include <cstring>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "api/energy_request.hpp"
#include "api/evaluation.hpp"
#include "api/json_text.hpp"
#include "api/request_memory.hpp"
#include "api/trajectory_request.hpp"
#include "support/bundled_catalog.hpp"
#include "trajectory/optimization.hpp"
#include "trajectory/simulation.hpp"

namespace appell {
namespace {

using nlohmann::json;

json seedRequest(int precision = 0) {
  json request = {{"preset", "negrean2015"}, {"trajectory", {{"samples", 10'001}}}};
  if (precision > 0) request["precision"] = precision;
  return request;
}

void engine(benchmark::State& state) {
  const api::EnergyRequest request = api::readEnergyRequest(seedRequest(), test::bundledCatalog());
  const int maxOrder = request.orders.back();
  engine::Evaluator evaluator(*request.model, maxOrder, api::kForceOrder);
  for (auto _ : state)
    benchmark::DoNotOptimize(api::evaluateSeries(*request.model, request.trajectory, evaluator, maxOrder));
  state.counters["samples"] = static_cast<double>(request.trajectory.time.size());
}

api::EnergyEvaluation seedEvaluation(int precision = 0) {
  return api::evaluateEnergy(api::readEnergyRequest(seedRequest(precision), test::bundledCatalog()));
}

// The response text piece by piece, each dropped once written (sent, for the server).
std::size_t sentBytes(std::shared_ptr<const api::EnergyEvaluation> evaluation) {
  api::EnergyTextStream stream(std::move(evaluation));
  std::size_t bytes = 0;
  for (std::string piece; stream.next(piece); piece.clear()) {
    benchmark::DoNotOptimize(piece.data());
    bytes += piece.size();
  }
  return bytes;
}

void encoding(benchmark::State& state, int precision) {
  const auto evaluation = std::make_shared<const api::EnergyEvaluation>(seedEvaluation(precision));
  std::size_t bytes = 0;
  for (auto _ : state) bytes = sentBytes(evaluation);
  state.counters["MB"] = static_cast<double>(bytes) / 1e6;
}

void total(benchmark::State& state, int precision) {
  const json request = seedRequest(precision);
  std::size_t bytes = 0;
  for (auto _ : state)
    bytes = sentBytes(std::make_shared<const api::EnergyEvaluation>(
        api::evaluateEnergy(api::readEnergyRequest(request, test::bundledCatalog()))));
  state.counters["MB"] = static_cast<double>(bytes) / 1e6;
}

// The same response as CBOR with typed arrays (what Accept: application/cbor answers).
void cborEncoding(benchmark::State& state) {
  const api::EnergyEvaluation evaluation = seedEvaluation();
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string cbor = api::energyCbor(evaluation, std::size_t(1) << 30);
    bytes = cbor.size();
    benchmark::DoNotOptimize(cbor.data());
  }
  state.counters["MB"] = static_cast<double>(bytes) / 1e6;
}

// Request to CBOR bytes, as POST /api/v1/energy answers `Accept: application/cbor`.
void cborTotal(benchmark::State& state) {
  const json request = seedRequest();
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string cbor =
        api::energyCbor(api::evaluateEnergy(api::readEnergyRequest(request, test::bundledCatalog())), std::size_t(1) << 30);
    bytes = cbor.size();
    benchmark::DoNotOptimize(cbor.data());
  }
  state.counters["MB"] = static_cast<double>(bytes) / 1e6;
}

// The floor under `encoding`: every number of the same response's series written by
// writeJsonNumber (std::to_chars) into one buffer, with a comma each, and no document around them.
void numbersOnly(benchmark::State& state) {
  const json document = json::from_cbor(api::energyCbor(seedEvaluation(), std::size_t(1) << 30), true, true,
                                        json::cbor_tag_handler_t::ignore);
  std::vector<double> numbers;
  const auto collect = [&numbers](const auto& self, const json& node) -> void {
    if (node.is_binary()) {
      const std::size_t first = numbers.size();
      numbers.resize(first + node.get_binary().size() / sizeof(double));
      std::memcpy(numbers.data() + first, node.get_binary().data(), node.get_binary().size());
    }
    if (node.is_object())
      for (const json& member : node) self(self, member);
  };
  collect(collect, document);
  std::string text(api::jsonArrayBound(numbers.size(), 1), ' ');
  std::size_t bytes = 0;
  for (auto _ : state) {
    char* at = text.data();
    for (const double x : numbers) {
      at = api::writeJsonNumber(at, x);
      *at++ = ',';
    }
    bytes = static_cast<std::size_t>(at - text.data());
    benchmark::DoNotOptimize(text.data());
  }
  state.counters["MB"] = static_cast<double>(bytes) / 1e6;
  state.counters["numbers"] = static_cast<double>(numbers.size());
}

// The seed's preset at the shortest duration joint 3's speed limit allows, request to text:
// about 40 trial durations of 201 samples each, then the response.
void tuneDuration(benchmark::State& state) {
  const json request = {{"preset", "negrean2015"}, {"tune_duration", {{"velocity", true}}}};
  for (auto _ : state) benchmark::DoNotOptimize(api::energyResponseText(request, test::bundledCatalog()));
}

// 1 s of the seed's FANUC (its payload included) at order 2, tolerance 1e-9, from rest held by
// the gravity torque, every joint's torque rising at 2 N·m/s: the integration and 101 samples
// with derivatives to q⁗ (what a response evaluates).
void simulation(benchmark::State& state) {
  const api::EnergyRequest request = api::readEnergyRequest(seedRequest(), test::bundledCatalog());
  const engine::Model& model = *request.model;
  trajectory::SimulationSpec spec;
  spec.order = 2;
  spec.duration = 1.0;
  spec.initial = Eigen::MatrixXd::Zero(model.dof, 3);
  spec.law = std::make_shared<trajectory::TimePolynomial>(Eigen::MatrixXd::Constant(model.dof, 1, 2.0));
  std::vector<double> times;
  for (int s = 0; s <= 100; ++s) times.push_back(s / 100.0);
  int steps = 0;
  for (auto _ : state) {
    const trajectory::SimulatedMotion motion(model, spec, times, 4);
    steps = motion.report().steps;
  }
  state.counters["steps"] = steps;
}

// Motion design of the seed's move at 1.0 s (its payload included; negrean2015_gentlest): ∫E^(2)
// by L-BFGS, 5 joints × 6 free control points (a degree-7 correction, 4 knots), to 1e-8
// relative; `limits`: also within the speed limits and |Q| ≤ 40, 20 N·m on joints 2, 3 (SLSQP);
// `knots` other than the preset's 4 (16: 187 nodes of its quadrature, where the limits are
// imposed from the start at 64 of them).
void optimize(benchmark::State& state, bool limits, int knots = 4) {
  json request = {{"preset", "negrean2015_gentlest"}};
  if (knots != 4) request["trajectory"]["optimize"]["knots"] = knots;
  if (limits)
    request["trajectory"]["optimize"]["limits"] = {{"velocity", true}, {"generalized_force", {nullptr, 40, 20, nullptr, nullptr}}};
  const api::EnergyRequest read = api::readEnergyRequest(request, test::bundledCatalog());
  const api::OptimizeRequest& design = read.trajectory.optimize.value();
  trajectory::OptimizationReport report;
  for (auto _ : state)
    report = trajectory::optimizeMotion(*read.model, *read.trajectory.motion, design.shape, design.spec).report;
  state.counters["evaluations"] = report.evaluations;
  state.counters["iterations"] = report.iterations;
  state.counters["reduction_percent"] = 100 * (1 - report.objectiveEnd / report.objectiveStart);
}

// The same response through a nlohmann::json tree and its dump().
void treeEncoding(benchmark::State& state) {
  const api::EnergyEvaluation evaluation = seedEvaluation();
  for (auto _ : state) {
    const std::string text = api::energyDocument(evaluation).dump(-1, ' ', false, json::error_handler_t::replace);
    benchmark::DoNotOptimize(text.data());
  }
}

const bool kRegistered = [] {
  api::retainFreedMemory();  // as `appell` does at start-up (the engine benchmarks do not allocate)
  const auto add = [](const char* name, auto function) {
    benchmark::RegisterBenchmark(name, function)->Unit(benchmark::kMillisecond)->UseRealTime();
  };
  add("BM_SeedRequest10001/engine", engine);
  add("BM_SeedRequest10001/encoding", [](benchmark::State& s) { encoding(s, 0); });
  add("BM_SeedRequest10001/total", [](benchmark::State& s) { total(s, 0); });
  add("BM_SeedRequest10001/encoding/precision:6", [](benchmark::State& s) { encoding(s, 6); });
  add("BM_SeedRequest10001/total/precision:6", [](benchmark::State& s) { total(s, 6); });
  add("BM_SeedRequest10001/cbor_total", cborTotal);
  add("BM_SeedRequest10001/numbers_only", numbersOnly);
  add("BM_SeedRequest10001/tree_encoding", treeEncoding);
  add("BM_SeedRequest10001/cbor_encoding", cborEncoding);
  add("BM_TuneDuration/negrean2015", tuneDuration);
  add("BM_Simulation/negrean2015/order2/1s", simulation);
  add("BM_Optimize/energy_2/fanuc_lrmate200ic5h/K4", [](benchmark::State& s) { optimize(s, false); });
  add("BM_Optimize/energy_2/fanuc_lrmate200ic5h/K4/limits", [](benchmark::State& s) { optimize(s, true); });
  add("BM_Optimize/energy_2/fanuc_lrmate200ic5h/K16/limits", [](benchmark::State& s) { optimize(s, true, 16); });
  return true;
}();

}  // namespace
}  // namespace appell


