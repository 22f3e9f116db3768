// The seed's experiment as presets: the FANUC arm, joint 3 from 0 to π in 0.811 s, with the
// flange payload that makes the moment of inertia about axis 3 equal 0.701 kg·m².
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "api/energy_request.hpp"
#include "api/errors.hpp"
#include "support/bundled_catalog.hpp"
#include "api/presets.hpp"

namespace appell {
namespace {

using nlohmann::json;

using test::bundledCatalog;

TEST(Presets, ThePayloadGivesTheInertiaTheSeedImplies) {
  json request = api::expandPreset({{"preset", "negrean2015"}});
  request["trajectory"] = {{"type", "state"}, {"q", {0, 0, 0, 0, 0}}, {"qd", {0, 0, 1, 0, 0}}};
  const double inertia = 2 * api::energy(request, bundledCatalog())["energy"]["0"][0].get<double>();  // E^(0) = ½ I q̇²
  EXPECT_NEAR(inertia, 0.701, 1e-4);
}

TEST(Presets, Negrean2015ReproducesTheSeedPeaksAndFlagsTheSpeed) {
  const json r = api::energy({{"preset", "negrean2015"}}, bundledCatalog());
  const json& summary = r["summary"]["energy"];
  EXPECT_NEAR(summary["2"]["peak"].get<double>(), 1.1e5, 0.03 * 1.1e5);
  EXPECT_NEAR(summary["3"]["peak"].get<double>(), 2.2e7, 0.03 * 2.2e7);
  EXPECT_NEAR(summary["2"]["peak_time"].get<double>(), 0.811 / 2, 1e-12);
  // A degree-5 move peaks at 15/8 Δq/T = 7.26 rad/s, above joint 3's 6.9813 rad/s.
  ASSERT_EQ(r["warnings"].size(), 1u) << r["warnings"].dump();
  const json& w = r["warnings"][0];
  EXPECT_EQ(w["kind"], "velocity_limit");
  EXPECT_EQ(w["joint"], "joint_3");
  EXPECT_NEAR(w["value"].get<double>(), 15.0 / 8.0 * std::numbers::pi / 0.811, 1e-9);
  EXPECT_EQ(w["limit"].get<double>(), 6.9813);
  // The same move at the duration the speed limit allows raises no warning.
  const json slower = api::energy({{"preset", "negrean2015"}, {"trajectory", {{"duration", 15.0 / 8.0 * std::numbers::pi / 6.9813 + 1e-6}}}}, bundledCatalog());
  EXPECT_TRUE(slower["warnings"].empty()) << slower["warnings"].dump();
}

TEST(Presets, OnlyDegreeSevenAndNineStartTheJerkEnergyFromZero) {
  const json five = api::energy({{"preset", "negrean2015"}}, bundledCatalog());
  const json seven = api::energy({{"preset", "negrean2015_degree7"}}, bundledCatalog());
  const json nine = api::energy({{"preset", "negrean2015_degree9"}}, bundledCatalog());
  const double peak5 = five["summary"]["energy"]["2"]["peak"].get<double>();
  EXPECT_GT(five["energy"]["2"][0].get<double>(), 0.3 * peak5);  // jerk ≠ 0 at the start
  EXPECT_LT(seven["energy"]["2"][0].get<double>(), 1e-9 * peak5);
  EXPECT_GT(seven["energy"]["3"][0].get<double>(), 1.0);  // snap ≠ 0 at the start of degree 7
  EXPECT_LT(nine["energy"]["3"][0].get<double>(), 1e-6);
}

TEST(Presets, UnknownPresetIsNotFound) {
  try {
    api::energy({{"preset", "nope"}}, bundledCatalog());
    FAIL();
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.status, 404);
    EXPECT_EQ(e.field, "/preset");
  }
  EXPECT_EQ(api::presetList().size(), 4u);
}

}  // namespace
}  // namespace appell
