// The evaluator allocates nothing per sample: every heap allocation of the process is counted —
// operator new replaced, and malloc/calloc/realloc of the statically linked project code
// wrapped by the linker (--wrap; Eigen allocates with malloc) — and must not move while
// samples are evaluated.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "engine/evaluator.hpp"
#include "engine/forward_dynamics.hpp"
#include "model/urdf_loader.hpp"
#include "support/bundled_catalog.hpp"
#include "support/checks.hpp"
#include "support/robots.hpp"

namespace {
std::atomic<long> allocations{0};
}

extern "C" {
void* __real_malloc(std::size_t size);
void* __real_calloc(std::size_t count, std::size_t size);
void* __real_realloc(void* p, std::size_t size);
void* __wrap_malloc(std::size_t size) {
  ++allocations;
  return __real_malloc(size);
}
void* __wrap_calloc(std::size_t count, std::size_t size) {
  ++allocations;
  return __real_calloc(count, size);
}
void* __wrap_realloc(void* p, std::size_t size) {
  ++allocations;
  return __real_realloc(p, size);
}
}

void* operator new(std::size_t size) {
  ++allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace appell {
namespace {

void expectNoAllocationPerSample(const engine::Model& model, int maxOrder) {
  engine::Evaluator evaluator(model, maxOrder);
  std::mt19937 rng(3);
  std::vector<Eigen::MatrixXd> states;
  for (int s = 0; s < 2 * engine::kLanes; ++s)
    states.push_back(test::randomState(model.nq, evaluator.derivativeOrder(), rng));
  const long before = allocations.load();
  double sum = 0;
  for (int repeat = 0; repeat < 50; ++repeat)
    for (int s = 0; s < engine::kLanes; ++s) {
      evaluator.evaluate(states[s]);
      sum += evaluator.result(0).energy(maxOrder);
      evaluator.evaluateLanes(&states[s], engine::kLanes - s);
      sum += evaluator.result(0).generalizedForce(0, 0);
    }
  EXPECT_EQ(allocations.load() - before, 0);
  EXPECT_TRUE(std::isfinite(sum));
}

// The counter sees allocations at all (else the test below could not fail).
TEST(Allocation, TheCounterSeesEigenAndNew) {
  const long before = allocations.load();
  Eigen::MatrixXd m = Eigen::MatrixXd::Random(20, 20);
  auto* v = new std::vector<int>(100);
  EXPECT_GE(allocations.load() - before, 3);
  delete v;
  EXPECT_GT(m.norm(), 0);
}

TEST(Allocation, NoneWhileEvaluatingSamples) {
  expectNoAllocationPerSample(*test::bundledCatalog().model("fanuc_lrmate200ic5h"), 3);
  expectNoAllocationPerSample(model::loadUrdf(test::randomChainUrdf(15, 2)), 3);
  expectNoAllocationPerSample(model::loadUrdf(test::treeWithPrismaticUrdf()), 5);  // the general path
}

TEST(Allocation, NoneWhileSolvingForwardDynamics) {
  for (const std::string& urdf : {test::randomChainUrdf(15, 2), test::gripperUrdf(true)}) {
    const engine::Model model = model::loadUrdf(urdf);
    std::mt19937 rng(4);
    for (int order = 1; order <= 3; ++order) {
      engine::ForwardDynamics dynamics(model, order);
      const Eigen::MatrixXd u = test::randomState(model.dof, order, rng);
      const Eigen::VectorXd force = test::randomState(model.dof, 0, rng);
      dynamics.solve(u, force);  // warm
      const long before = allocations.load();
      double sum = 0;
      for (int repeat = 0; repeat < 20; ++repeat) sum += dynamics.solve(u, force)(0);
      EXPECT_EQ(allocations.load() - before, 0) << "order " << order;
      EXPECT_TRUE(std::isfinite(sum));
    }
  }
}

}  // namespace
}  // namespace appell
