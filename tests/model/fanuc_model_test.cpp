// The bundled FANUC LR Mate 200iC/5H: FANUC's published dimensions and limits, 26 kg,
// inertias consistent with the committed meshes, and the generator reproduces the files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "model/fanuc_lrmate.hpp"
#include "model/mass_properties.hpp"
#include "model/urdf_loader.hpp"
#include "support/checks.hpp"
#include "support/scratch.hpp"

namespace appell {
namespace {

const std::string kDirectory = APPELL_SOURCE_DIR "/models/fanuc_lrmate200ic5h";

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(FanucModel, HasThePublishedOriginsAxesAndLimits) {
  const engine::Model m = model::loadUrdfFile(kDirectory + "/fanuc_lrmate200ic5h.urdf");
  ASSERT_EQ(m.nq, 5);
  // Joint frames at the zero pose (origins chained, rpy 0), base frame.
  const Eigen::Vector3d origin[] = {{0, 0, 0.330}, {0.075, 0, 0.330}, {0.075, 0, 0.630}, {0.395, 0, 0.705}, {0.475, 0, 0.705}};
  const Eigen::Vector3d axis[] = {{0, 0, 1}, {0, 1, 0}, {0, -1, 0}, {0, -1, 0}, {-1, 0, 0}};
  const double lower[] = {-2.9671, -1.0472, -2.4784, -2.0944, -6.285};
  const double upper[] = {2.9671, 2.4435, 4.0143, 2.0944, 6.285};
  const double speed[] = {6.1087, 6.1087, 6.9813, 7.8540, 12.5664};
  for (int i = 0; i < 5; ++i) {
    SCOPED_TRACE(m.jointNames[i]);
    EXPECT_EQ(m.jointNames[i], "joint_" + std::to_string(i + 1));
    EXPECT_EQ(m.documentIndex[i], i);
    EXPECT_TRUE(test::relativelyNear(m.pose0[i].translation(), origin[i], 1e-15));
    EXPECT_TRUE(test::relativelyNear(m.pose0[i].linear(), Eigen::Matrix3d::Identity(), 1e-15));
    EXPECT_TRUE(test::relativelyNear(m.jointTwist[i].head<3>(), axis[i], 1e-15));
    EXPECT_EQ(m.limits[i].lower, lower[i]);
    EXPECT_EQ(m.limits[i].upper, upper[i]);
    EXPECT_EQ(m.limits[i].velocity, speed[i]);
  }
}

TEST(FanucModel, WeighsTheBrochuresTwentySixKilograms) {
  double total = 0;
  for (const auto& link : model::fanucLinks()) {
    EXPECT_GT(link.body.mass, 0.05) << link.name;
    total += link.body.mass;
  }
  EXPECT_NEAR(total, 26.0, 0.26);
}

// Each committed mesh, read back through assimp, at its link's density gives the URDF's
// centre of mass and inertia.
TEST(FanucModel, InertialsAreThoseOfTheMeshes) {
  const engine::Model m = model::loadUrdfFile(kDirectory + "/fanuc_lrmate200ic5h.urdf");
  for (int i = 0; i < m.nq; ++i) {
    SCOPED_TRACE(m.bodyNames[i]);
    const model::MeshMassProperties solid =
        model::meshMassProperties(model::loadMesh(kDirectory + "/meshes/" + m.bodyNames[i] + ".stl"));
    EXPECT_TRUE(solid.closed);
    EXPECT_TRUE(solid.outward);
    const engine::MassProperties fromMesh = model::massPropertiesWithMass(solid, m.body[i].mass);
    EXPECT_TRUE(test::relativelyNear(fromMesh.com, m.body[i].com, 1e-5));
    const double scale = m.body[i].inertia.norm();
    EXPECT_LT((fromMesh.inertia - m.body[i].inertia).norm(), 1e-5 * scale);
  }
}

TEST(FanucModel, GeneratorReproducesTheCommittedFiles) {
  const std::string out = (test::scratchDirectory() / "fanuc").string();
  model::writeFanucModel(out);
  EXPECT_EQ(readFile(out + "/fanuc_lrmate200ic5h.urdf"), readFile(kDirectory + "/fanuc_lrmate200ic5h.urdf"))
      << "run build/appell_make_models models";
  for (const auto& link : model::fanucLinks()) {
    const model::TriangleMesh fresh = model::loadMesh(out + "/meshes/" + link.name + ".stl");
    const model::TriangleMesh committed = model::loadMesh(kDirectory + "/meshes/" + link.name + ".stl");
    ASSERT_EQ(fresh.triangles.size(), committed.triangles.size()) << link.name;
    ASSERT_EQ(fresh.vertices.size(), committed.vertices.size()) << link.name;
    double worst = 0;
    for (std::size_t v = 0; v < fresh.vertices.size(); ++v)
      worst = std::max(worst, (fresh.vertices[v] - committed.vertices[v]).cwiseAbs().maxCoeff());
    EXPECT_LT(worst, 1e-7) << link.name;
  }
  std::filesystem::remove_all(out);
}

}  // namespace
}  // namespace appell
