// The floating-point operations of one sample of the evaluator's batched full evaluation
// (E^(0..3) with highest parts and shares, ∂E^(p)/∂q^(p+1), Q, dQ/dt, d²Q/dt²), counted by
// instrumentation: this tool is built from the engine's sources with APPELL_COUNT_FLOPS, so
// every lane-wide +, − and × of the kernel adds to engine::laneOperations (lanes.hpp). One
// lane-wide operation is one operation per sample; a fused multiply-add counts as two.
// sin and cos (libmvec, two calls per joint) are listed apart, not counted.
//
// What the pass executes depends on the tree's shape and the orders only, not on the numbers:
// a serial chain of 5 revolute joints executes what the FANUC does. The chains here are random
// (no constant exactly 1, which the counter would take for a folded binomial: lanes.hpp).
//
// Run: build/tests/appell_flops [robot=ns ...]  with the batched ns per sample that
// appell_bench printed for a robot (fanuc_lrmate200ic5h, chain7, ...), it also prints the
// rate and its fraction of the peak, kLanes × 2 FMA units × 2 FLOPs × the clock, measured by
// a chain of dependent adds (one per cycle; pass --ghz=G to set it instead).
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <time.h>

#include "engine/evaluator.hpp"
#include "engine/model.hpp"

namespace {

using namespace appell;

// n revolute joints in series, random axes and bodies (the count does not depend on them).
engine::Model serialChain(int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<engine::JointSpec> joints(n);
  for (int i = 0; i < n; ++i) {
    engine::JointSpec& j = joints[i];
    j.jointName = std::string("j").append(std::to_string(i + 1));
    j.bodyName = std::string("l").append(std::to_string(i + 1));
    j.parent = i - 1;
    j.axis = engine::Vector3(u(rng), u(rng), u(rng)).normalized();
    j.point = engine::Vector3(u(rng), u(rng), 0.2 * i);
    j.body.mass = 1 + std::abs(u(rng));
    j.body.com = engine::Vector3(u(rng), u(rng), u(rng)) * 0.1;
    j.body.inertia = engine::Vector3(0.02, 0.03, 0.04).asDiagonal();
  }
  return engine::buildModel(joints, engine::Vector3(0, 0, -9.81));
}

// The clock /proc/cpuinfo states (in a virtual machine the nominal one, not the boost clock).
double statedClockGhz() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("cpu MHz", 0) == 0) return std::atof(line.substr(line.find(':') + 1).c_str()) / 1000;
  return 0;
}

// This thread's processor time, ns (time-slices given to others do not count).
double threadNanoseconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e9 * static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec);
}

// The clock the core runs at now: a chain of dependent integer adds retires one per cycle.
double measuredClockGhz() {
#if defined(__x86_64__)
  constexpr long kAdds = 1'000'000'000;
  const double start = threadNanoseconds();
  long counter = kAdds, sum = 0;
  __asm__ volatile(
      "1:\n\t"
      "add $1, %1\n\tadd $1, %1\n\tadd $1, %1\n\tadd $1, %1\n\t"
      "sub $4, %0\n\tjnz 1b"
      : "+r"(counter), "+r"(sum));
  return kAdds / (threadNanoseconds() - start);
#else
  return 0;
#endif
}

}  // namespace

int main(int argc, char** argv) {
  const double stated = statedClockGhz(), measured = measuredClockGhz();
  double ghz = measured > 0 ? measured : stated;
  std::map<std::string, double> nsPerSample;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    const auto eq = arg.find('=');
    if (eq == std::string::npos) {
      std::fprintf(stderr, "usage: appell_flops [--ghz=G] [robot=ns-per-sample ...]\n");
      return 2;
    }
    (arg.rfind("--ghz=", 0) == 0 ? ghz : nsPerSample[arg.substr(0, eq)]) = std::atof(arg.c_str() + eq + 1);
  }
  const double peak = engine::kLanes * 2 * 2 * ghz;  // FLOPs per ns on one core
  std::printf("clock: %.2f GHz measured (dependent adds), %.2f GHz stated by /proc/cpuinfo\n", measured, stated);
  std::printf("batched full evaluation, %d lanes; peak %d x 2 FMA x 2 x %.2f GHz = %.1f GFLOP/s per core\n",
              engine::kLanes, engine::kLanes, ghz, peak);
  std::printf("%-20s %8s %14s %12s %10s\n", "robot", "joints", "FLOPs/sample", "sin+cos", "of peak");
  const std::pair<const char*, int> robots[] = {
      {"fanuc_lrmate200ic5h", 5}, {"chain7", 7}, {"chain15", 15}, {"chain30", 30}, {"chain60", 60}};
  for (const auto& [name, n] : robots) {
    const engine::Model model = serialChain(n);
    engine::Evaluator evaluator(model, 3, 2);
    const Eigen::MatrixXd qk = Eigen::MatrixXd::Constant(n, evaluator.derivativeOrder() + 1, 0.3);
    std::vector<Eigen::MatrixXd> batch(engine::kLanes, qk);
    engine::laneOperations = 0;
    evaluator.evaluateLanes(batch.data(), engine::kLanes);
    const long long flops = engine::laneOperations;
    std::printf("%-20s %8d %14lld %12d", name, n, flops, 2 * n);
    if (const auto it = nsPerSample.find(name); it != nsPerSample.end() && it->second > 0)
      std::printf(" %9.1f%%  (%.1f GFLOP/s at %.0f ns)", 100 * flops / it->second / peak, flops / it->second,
                  it->second);
    std::printf("\n");
  }
  return 0;
}
