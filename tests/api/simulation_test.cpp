// The "simulation" trajectory type over the API: orders 1, 2 and 3 of the same physics agree,
// the prescribed law is what the response's generalized forces give back along the motion, the
// matrix form's outputs (mass_matrix, equation_terms) against Orocos KDL, and bad input.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "api/energy_request.hpp"
#include "api/errors.hpp"
#include "model/urdf_loader.hpp"
#include "support/api_checks.hpp"
#include "support/bundled_catalog.hpp"
#include "support/checks.hpp"
#include "support/kdl_reference.hpp"
#include "support/robots.hpp"

namespace appell {
namespace {

using nlohmann::json;
using test::bundledCatalog;

constexpr const char* kFanuc = "fanuc_lrmate200ic5h";

json run(const json& request) { return api::energy(request, bundledCatalog()); }

Eigen::MatrixXd matrixOf(const json& rows) {
  Eigen::MatrixXd m(rows.size(), rows[0].size());
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t c = 0; c < rows[r].size(); ++c) m(r, c) = rows[r][c].get<double>();
  return m;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

const json kStart = {{"q", {0.1, -0.3, 0.4, 0.2, -0.5}}, {"qd", {0.5, 0.2, -0.4, 0.3, 0.1}}, {"qdd", {0.0, 0.4, -0.2, 0.1, 0.3}}};
// τ̇(t) = a + b t
const json kRate = {{0.5, -2.0}, {3.0, 1.0}, {-2.0, 4.0}, {0.2, -0.5}, {0.1, 0.3}};

json simulation(int order, json initial, const std::string& lawKey, json law) {
  json t = {{"type", "simulation"}, {"order", order}, {"duration", 0.6}, {"samples", 13}, {"initial", std::move(initial)},
            {"tolerance", 1e-11}};
  t[lawKey] = std::move(law);
  return {{"model", kFanuc}, {"trajectory", t}};
}

// Order 2 driven by τ̇, order 1 by τ(0) + ∫τ̇ (τ(0) as order 2 reports it), order 3 by τ̈ = b
// from order 2's initial jerk: the same motion to 1e-6.
TEST(SimulationRequest, OrdersOneTwoAndThreeAgreeOnTheFanuc) {
  const json second = run(simulation(2, kStart, "generalized_force_rate", {{"polynomial", kRate}}));
  ASSERT_FALSE(second.contains("error")) << second.dump();
  const json& tau0 = second["simulation"]["initial_generalized_force"];
  json torque = json::array(), secondRate = json::array();
  for (int c = 0; c < 5; ++c) {
    torque.push_back({tau0[c], kRate[c][0], 0.5 * kRate[c][1].get<double>()});
    secondRate.push_back(kRate[c][1]);
  }
  const json first = run(simulation(1, {{"q", kStart["q"]}, {"qd", kStart["qd"]}}, "generalized_force", {{"polynomial", torque}}));
  json start3 = kStart;
  start3["qddd"] = second["qddd"][0];
  const json third = run(simulation(3, start3, "generalized_force_rate2", {{"constant", secondRate}}));
  for (const json* other : {&first, &third}) {
    ASSERT_FALSE(other->contains("error")) << other->dump();
    for (const char* key : {"q", "qd", "qdd"})
      EXPECT_TRUE(test::relativelyNear(matrixOf((*other)[key]), matrixOf(second[key]), 1e-6)) << key;
  }
  // Order 3 started where order 2 implies: its initial τ̇ is order 2's law at 0.
  for (int c = 0; c < 5; ++c)
    EXPECT_NEAR(third["simulation"]["initial_generalized_force_rate"][c].get<double>(), kRate[c][0].get<double>(), 1e-9);
}

// Along the simulated motion, dQ/dt (computed from the motion as for any trajectory) is the law.
TEST(SimulationRequest, ThePrescribedRateIsTheResponsesForceRate) {
  const json response = run(simulation(2, kStart, "generalized_force_rate", {{"polynomial", kRate}}));
  ASSERT_FALSE(response.contains("error")) << response.dump();
  const json& time = response["time"];
  for (std::size_t s = 0; s < time.size(); ++s) {
    const double t = time[s];
    for (int c = 0; c < 5; ++c) {
      const double law = kRate[c][0].get<double>() + kRate[c][1].get<double>() * t;
      EXPECT_NEAR(response["generalized_force"]["1"][s][c].get<double>(), law, 1e-8 * (1 + std::abs(law)));
    }
  }
  const json& sim = response["simulation"];
  EXPECT_EQ(sim["order"], 2);
  EXPECT_GT(sim["steps"].get<int>(), 5);
  EXPECT_LE(sim["worst_error"].get<double>(), 1.0);
  EXPECT_LT(sim["energy_balance_residual"].get<double>(), 1e-7 * sim["energy_scale"].get<double>());
  EXPECT_EQ(response["summary"]["energy"].size(), 4u);  // every energy, as for any trajectory
}

TEST(SimulationRequest, FreeMotionOfAGripperWithMimicsConservesEnergy) {
  const json request = {{"urdf", test::gripperUrdf(true)},
                        {"gravity", {0, 0, 0}},
                        {"trajectory",
                         {{"type", "simulation"},
                          {"order", 1},
                          {"duration", 1.0},
                          {"initial", {{"q", {0.1, 0.2, -0.1, 0.01}}, {"qd", {0.5, -0.3, 0.8, 0.02}}}}}}};
  const json response = run(request);
  ASSERT_FALSE(response.contains("error")) << response.dump();
  ASSERT_EQ(response["mimic"].size(), 2u);
  const json& energy = response["energy"]["0"];
  for (const json& e : energy) EXPECT_NEAR(e.get<double>(), energy[0].get<double>(), 1e-7 * energy[0].get<double>());
}

// M against KDL's JntToMass, and the order-1 term of ∂E^(1)/∂q̈ = M q̈ + b_1: b_1 is C(q, q̇) q̇ (JntToCoriolis).
TEST(SimulationRequest, MassMatrixAndEquationTermsMatchKdl) {
  const std::string urdf = readFile(APPELL_SOURCE_DIR "/models/fanuc_lrmate200ic5h/fanuc_lrmate200ic5h.urdf");
  const json response = run({{"model", kFanuc},
                             {"outputs", {"q", "qd", "mass_matrix", "equation_terms"}},
                             {"trajectory", {{"type", "polynomial"}, {"degree", 5}, {"duration", 1.0}, {"samples", 5},
                                             {"start", {0, 0, 0, 0, 0}}, {"goal", {1, -0.5, 0.8, 0.3, 1.2}}}}});
  ASSERT_FALSE(response.contains("error")) << response.dump();
  EXPECT_FALSE(response.contains("energy"));
  for (int s = 0; s < 5; ++s) {
    const Eigen::VectorXd q = matrixOf(response["q"]).row(s).transpose(), qd = matrixOf(response["qd"]).row(s).transpose();
    EXPECT_TRUE(test::relativelyNear(matrixOf(response["mass_matrix"][s]), test::kdlMassMatrix(urdf, "base_link", "flange", q), 1e-10));
    EXPECT_TRUE(test::relativelyNear(matrixOf(response["equation_terms"]["1"]).row(s).transpose(),
                                     test::kdlCoriolis(urdf, "base_link", "flange", q, qd), 1e-10));
  }
  // Not sent unless asked for.
  EXPECT_FALSE(run({{"model", kFanuc}, {"trajectory", {{"type", "state"}, {"q", {0, 0, 0, 0, 0}}}}}).contains("mass_matrix"));
}

struct BadSimulation {
  const char* name;
  json patch;  // merged into the trajectory
  const char* field;
};

class SimulationErrors : public ::testing::TestWithParam<BadSimulation> {};

TEST_P(SimulationErrors, NameTheField) {
  json request = simulation(2, kStart, "generalized_force_rate", {{"constant", {0, 0, 0, 0, 0}}});
  request["trajectory"].merge_patch(GetParam().patch);
  EXPECT_TRUE(test::refusedAt([&] { run(request); }, GetParam().field));
}

INSTANTIATE_TEST_SUITE_P(
    Requests, SimulationErrors,
    ::testing::Values(
        BadSimulation{"MissingQdd", {{"initial", {{"qdd", nullptr}}}}, "/trajectory/initial/qdd"},
        BadSimulation{"QdddAtOrderTwo", {{"initial", {{"qddd", {0, 0, 0, 0, 0}}}}}, "/trajectory/initial/qddd"},
        BadSimulation{"LawOfTheWrongSize", {{"generalized_force_rate", {{"constant", {1, 2}}}}}, "/trajectory/generalized_force_rate/constant"},
        BadSimulation{"LawOfAnotherOrder", {{"generalized_force", {{"constant", {0, 0, 0, 0, 0}}}}}, "/trajectory/generalized_force"},
        BadSimulation{"NoLawAtOrderTwo", {{"generalized_force_rate", nullptr}}, "/trajectory/generalized_force_rate"},
        BadSimulation{"ZeroTolerance", {{"tolerance", 0}}, "/trajectory/tolerance"},
        BadSimulation{"NegativeDuration", {{"duration", -1}}, "/trajectory/duration"},
        BadSimulation{"OrderFour", {{"order", 4}}, "/trajectory/order"},
        BadSimulation{"LawTimesShort", {{"generalized_force_rate", {{"constant", nullptr}, {"times", {0, 0.3}}, {"values", {{0, 0, 0, 0, 0}, {1, 1, 1, 1, 1}}}}}}, "/trajectory/generalized_force_rate/times"},
        BadSimulation{"BlowUp", {{"generalized_force_rate", {{"constant", {1e305, 0, 0, 0, 0}}}}}, "/trajectory"}),
    [](const ::testing::TestParamInfo<BadSimulation>& info) { return info.param.name; });

// An accelerometer on a simulated arm reads at the samples what it reads on the same states
// given one by one; measurements to compare with are refused (delays fall between samples).
TEST(SimulationRequest, AnAccelerometerReadsTheSimulatedStates) {
  json request = {{"model", "planar_2r"}, {"orders", {0}}, {"outputs", {"q", "qd", "qdd"}},
                  {"sensor", {{"link", "lower"}, {"point", {0.1, 0, 0}}, {"axis", {0, 0, 1}}}},
                  {"trajectory", {{"type", "simulation"}, {"order", 1}, {"duration", 0.5}, {"samples", 6},
                                  {"initial", {{"q", {0.2, 0.5}}, {"qd", {0, 0}}}}}}};
  const json simulated = run(request);
  ASSERT_EQ(simulated["sensor"]["reading"].size(), 6u);
  for (int i = 0; i < 6; ++i) {
    json state = request;
    state["trajectory"] = {{"type", "state"}, {"q", simulated["q"][i]}, {"qd", simulated["qd"][i]}, {"qdd", simulated["qdd"][i]}};
    EXPECT_TRUE(test::relativelyNear(simulated["sensor"]["reading"][i].get<double>(), run(state)["sensor"]["reading"][0].get<double>(), 1e-12))
        << i;
  }
  request["sensor"]["measured"] = {{"times", {0, 0.25, 0.5}}, {"values", {1, 2, 3}}};
  EXPECT_TRUE(test::refusedAt([&] { run(request); }, "/sensor/measured"));
}

TEST(SimulationRequest, ABlowUpSaysWhenAndWhichJoint) {
  try {
    run(simulation(2, kStart, "generalized_force_rate", {{"constant", {1e305, 0, 0, 0, 0}}}));
    FAIL() << "no error";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.status, 422);
    EXPECT_EQ(e.code, "simulation_failed");
    EXPECT_NE(std::string(e.what()).find("t = "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("joint "), std::string::npos) << e.what();
  }
}

// A joint at 1e10 rad/s moves 1e7 rad in the old fixed first step of 1 ms, which the relative
// error test accepted and the next step overflowed: "blew up at t = 0.001 s". The first step now
// follows the initial speed, and the failure is the real one, the step budget, near the start.
TEST(SimulationRequest, AFastStartIsNotABlowUpOfTheFirstStep) {
  const json request = {{"model", "planar_2r"}, {"gravity", {0, 0, 0}},
                        {"trajectory", {{"type", "simulation"}, {"order", 1}, {"duration", 0.01},
                                        {"initial", {{"q", {0.3, 1.2}}, {"qd", {1e10, 0}}}}, {"samples", 3}}}};
  try {
    run(request);
    FAIL() << "no error";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.code, "simulation_failed");
    EXPECT_EQ(std::string(e.what()).find("blew up"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("steps"), std::string::npos) << e.what();
  }
}

// The free planar 2R for 100 s at order 3 and a loose tolerance drifts: the energy gained and
// the work done (none) differ by 0.95 J of 8.7 J, which is said; order 1 keeps it to 3e-4.
TEST(SimulationRequest, ADriftingIntegrationIsWarnedOf) {
  const auto warned = [](int order) {
    json initial = {{"q", {0.3, 1.2}}, {"qd", {0.5, -1.0}}};
    if (order >= 2) initial["qdd"] = {23.021125564773143, -36.44437083782816};
    if (order >= 3) initial["qddd"] = {10.45248477134501, -79.23013702702826};
    json t = {{"type", "simulation"}, {"order", order}, {"duration", 100}, {"initial", initial}, {"tolerance", 1e-6}, {"samples", 101}};
    if (order == 3) t["generalized_force_rate2"] = {{"constant", {0, 0}}};
    const json response = run({{"model", "planar_2r"}, {"trajectory", t}, {"orders", {0}}});
    for (const json& w : response["warnings"])
      if (w["kind"] == "energy_not_conserved") return true;
    return false;
  };
  EXPECT_TRUE(warned(3));
  EXPECT_FALSE(warned(1));
}

// Explicit times may lie within rounding outside [0, duration]: before the start is the start.
TEST(SimulationRequest, TimesWithinRoundingOfTheStartAreTheInitialState) {
  json request = simulation(1, {{"q", kStart["q"]}, {"qd", kStart["qd"]}}, "generalized_force", {{"constant", {0, 0, 0, 0, 0}}});
  request["trajectory"].erase("samples");
  request["trajectory"]["at"] = {-5e-10, 0.3, 0.6 + 5e-10};
  const json response = run(request);
  ASSERT_FALSE(response.contains("error")) << response.dump();
  EXPECT_EQ(response["q"][0], kStart["q"]);
  EXPECT_EQ(response["time"].size(), 3u);
}

TEST(SimulationRequest, AValuesLawThatIsARampDrivesLikeThePolynomialRamp) {
  json ramp = json::array(), values = json::array();
  for (int c = 0; c < 5; ++c) ramp.push_back({kRate[c][0]});
  const json times = {0.0, 0.2, 0.45, 0.6};
  for (double t : times) {
    json v = json::array();
    for (int c = 0; c < 5; ++c) v.push_back(kRate[c][0].get<double>() + kRate[c][1].get<double>() * t);
    values.push_back(v);
  }
  const json a = run(simulation(2, kStart, "generalized_force_rate", {{"polynomial", kRate}}));
  const json b = run(simulation(2, kStart, "generalized_force_rate", {{"times", times}, {"values", values}}));
  EXPECT_TRUE(test::relativelyNear(matrixOf(a["q"]), matrixOf(b["q"]), 1e-9));
}

}  // namespace
}  // namespace appell
