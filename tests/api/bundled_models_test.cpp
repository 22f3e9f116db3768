// Every bundled model: a state request's generalized forces agree with Orocos KDL reading the
// same URDF file (an independent parser and an independent recursive Newton–Euler).
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <random>

#include "api/energy_request.hpp"
#include "support/bundled_catalog.hpp"
#include "support/checks.hpp"
#include "support/kdl_reference.hpp"

namespace appell {
namespace {

using nlohmann::json;

struct Chain {
  const char* id;
  const char* root;
  const char* tip;
};

void PrintTo(const Chain& c, std::ostream* os) { *os << c.id; }

class BundledModels : public ::testing::TestWithParam<Chain> {};

TEST_P(BundledModels, StateRequestMatchesKdl) {
  const Chain chain = GetParam();
  std::ifstream in(std::string(APPELL_SOURCE_DIR "/models/") + chain.id + "/" + chain.id + ".urdf");
  const std::string urdf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const int n = test::bundledCatalog().find(chain.id)->dof;
  std::mt19937 rng(17);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::MatrixXd qk = test::randomState(n, 2, rng, 1.0);
    auto vec = [&](int k) { return std::vector<double>(qk.col(k).data(), qk.col(k).data() + n); };
    const json response = api::energy(
        {{"model", chain.id}, {"trajectory", {{"type", "state"}, {"q", vec(0)}, {"qd", vec(1)}, {"qdd", vec(2)}}}},
        test::bundledCatalog());
    const test::KdlTorques kdl =
        test::kdlInverseDynamics(urdf, chain.root, chain.tip, qk.col(0), qk.col(1), qk.col(2), {0, 0, -9.81});
    ASSERT_EQ(kdl.jointNames, response["joints"].get<std::vector<std::string>>());
    const std::vector<double> q = response["generalized_force"]["0"][0].get<std::vector<double>>();
    EXPECT_TRUE(test::relativelyNear(Eigen::Map<const Eigen::VectorXd>(q.data(), n), kdl.tau, 1e-10));
  }
}

INSTANTIATE_TEST_SUITE_P(Catalogue, BundledModels,
                         ::testing::Values(Chain{"fanuc_lrmate200ic5h", "base_link", "flange"}, Chain{"pendulum", "base", "arm"},
                                           Chain{"planar_2r", "base", "lower"}, Chain{"scara", "base", "tool"}),
                         [](const auto& info) { return std::string(info.param.id); });

TEST(BundledModels, EveryModelOfTheCatalogueIsTested) { EXPECT_EQ(test::bundledCatalog().entries().size(), 4u); }

}  // namespace
}  // namespace appell
