// The renderer: scenes (no GL), golden images, determinism, silhouettes that move with the
// joints, image size limits, PNG, the render request and `appell render`.
//
// Golden images live in renders/golden/ (400 × 300, the FANUC arm and the pendulum at named
// poses). To regenerate them after an intended change of the picture, run
//   APPELL_UPDATE_GOLDENS=1 build/tests/render_tests --gtest_filter='Golden*'
// then look at the new PNGs before committing them.
//
// Tolerance: a pixel matches when every channel differs by at most 2 (of 255), and an image
// matches when at least 99.9 % of its pixels match. Same Mesa + llvmpipe on the same CPU gives
// identical pixels (checked exactly below), so the slack only absorbs what another machine
// may change: LLVM generating different code for another vector width or FMA contracting
// the lighting arithmetic differently (a rounding step of 1–2 in 8-bit colour over smooth
// shading), and the coverage of a few multisampled edge pixels flipping (large differences
// but at most ~120 of the 120,000 pixels, 0.1 %). A wrong camera, light, colour or pose
// changes thousands of pixels by far more than 2 and fails.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <thread>

#include "api/errors.hpp"
#include "api/render_request.hpp"
#include "engine/data.hpp"
#include "engine/forward_kinematics.hpp"
#include "model/catalog.hpp"
#include "model/urdf_loader.hpp"
#include "render/contact_sheet.hpp"
#include "render/offscreen.hpp"
#include "render/png.hpp"
#include "render/scene.hpp"
#include "support/robots.hpp"
#include "support/scratch.hpp"

namespace appell {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
constexpr double kPi = std::numbers::pi;

const model::ModelCatalog& catalog() {
  static const model::ModelCatalog instance(APPELL_SOURCE_DIR "/models");
  return instance;
}

// One context for the whole suite (creating one costs ~0.1 s).
render::Renderer& renderer() {
  static render::Renderer instance;
  return instance;
}

fs::path outputDir() {
  const fs::path dir = test::scratchDirectory();
  fs::create_directories(dir);
  return dir;
}

// ---------------------------------------------------------------------------------------------
// Comparing images

struct Comparison {
  long long mismatched = 0;  // pixels with some channel off by more than the tolerance
  int maxDelta = 0;          // largest channel difference
  long long pixels = 0;
  double mismatchedFraction() const { return pixels ? static_cast<double>(mismatched) / pixels : 1.0; }
};

constexpr int kChannelTolerance = 2;          // of 255
constexpr double kMismatchAllowance = 0.001;  // 0.1 % of the pixels

Comparison compare(const render::Image& a, const render::Image& b, int tolerance) {
  Comparison c;
  c.pixels = static_cast<long long>(a.width) * a.height;
  for (std::size_t i = 0; i < a.rgba.size(); i += 4) {
    int worst = 0;
    for (int k = 0; k < 4; ++k) worst = std::max(worst, std::abs(int(a.rgba[i + k]) - int(b.rgba[i + k])));
    c.maxDelta = std::max(c.maxDelta, worst);
    if (worst > tolerance) ++c.mismatched;
  }
  return c;
}

// The golden faded to grey, with the pixels out of tolerance in red.
render::Image diffImage(const render::Image& golden, const render::Image& actual, int tolerance) {
  render::Image diff = golden;
  for (std::size_t i = 0; i < diff.rgba.size(); i += 4) {
    int worst = 0;
    for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(int(golden.rgba[i + k]) - int(actual.rgba[i + k])));
    const auto grey = static_cast<std::uint8_t>(160 + (golden.rgba[i] + golden.rgba[i + 1] + golden.rgba[i + 2]) / 12);
    if (worst > tolerance) diff.rgba[i] = 255, diff.rgba[i + 1] = 0, diff.rgba[i + 2] = 0;
    else diff.rgba[i] = diff.rgba[i + 1] = diff.rgba[i + 2] = grey;
    diff.rgba[i + 3] = 255;
  }
  return diff;
}

bool updatingGoldens() {
  const char* env = std::getenv("APPELL_UPDATE_GOLDENS");
  return env != nullptr && std::string(env) == "1";
}

void expectMatchesGolden(const render::Image& actual, const std::string& name) {
  const fs::path golden = fs::path(APPELL_SOURCE_DIR) / "renders" / "golden" / (name + ".png");
  if (updatingGoldens()) {
    fs::create_directories(golden.parent_path());
    render::writePng(golden.string(), actual, render::PngChannels::kRgba, {}, render::PngCompression::kSmall);
    std::printf("wrote golden %s\n", golden.c_str());
    return;
  }
  ASSERT_TRUE(fs::exists(golden)) << golden << " is missing; run with APPELL_UPDATE_GOLDENS=1 to create it";
  const render::Image expected = render::readPng(golden.string());
  ASSERT_EQ(expected.width, actual.width) << name;
  ASSERT_EQ(expected.height, actual.height) << name;
  const Comparison c = compare(expected, actual, kChannelTolerance);
  if (c.mismatchedFraction() > kMismatchAllowance) {
    const fs::path dir = outputDir();
    const fs::path actualPath = dir / (name + ".actual.png"), diffPath = dir / (name + ".diff.png");
    render::writePng(actualPath.string(), actual);
    render::writePng(diffPath.string(), diffImage(expected, actual, kChannelTolerance));
    ADD_FAILURE() << name << ": " << c.mismatched << " of " << c.pixels << " pixels differ by more than "
                  << kChannelTolerance << " (largest difference " << c.maxDelta << ", allowed "
                  << static_cast<int>(kMismatchAllowance * c.pixels) << ").\n  actual: " << actualPath.string()
                  << "\n  diff (red = out of tolerance): " << diffPath.string() << "\n  golden: " << golden.string();
  }
}

json poseRequest(const std::string& model, const std::vector<double>& q) {
  return {{"model", model}, {"q", q}, {"width", 400}, {"height", 300}};
}

// ---------------------------------------------------------------------------------------------
// Golden images

TEST(Golden, FanucZeroPose) {
  expectMatchesGolden(api::renderImage(poseRequest("fanuc_lrmate200ic5h", {0, 0, 0, 0, 0}), catalog(), renderer()),
                      "fanuc_zero");
}

// The seed's experiment: joint 3 from 0 to π (preset negrean2015) at its start, middle and end.
TEST(Golden, Negrean2015StartMiddleEnd) {
  std::vector<render::Image> frames;
  std::vector<double> times, q3;
  api::renderTrajectory({{"preset", "negrean2015"}, {"width", 400}, {"height", 300}}, 3, catalog(), renderer(),
                        [&](int, double t, const Eigen::VectorXd& q, const render::Image& image) {
                          frames.push_back(image);
                          times.push_back(t);
                          q3.push_back(q(2));
                        });
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_DOUBLE_EQ(times[0], 0.0);
  EXPECT_NEAR(times[1], 0.811 / 2, 1e-12);
  EXPECT_DOUBLE_EQ(times[2], 0.811);
  EXPECT_NEAR(q3[0], 0.0, 1e-12);
  EXPECT_NEAR(q3[1], kPi / 2, 1e-9);  // a symmetric rest-to-rest move is half-way at half time
  EXPECT_NEAR(q3[2], kPi, 1e-9);
  expectMatchesGolden(frames[0], "negrean2015_start");
  expectMatchesGolden(frames[1], "negrean2015_middle");
  expectMatchesGolden(frames[2], "negrean2015_end");
}

TEST(Golden, PendulumZeroPose) {
  expectMatchesGolden(api::renderImage(poseRequest("pendulum", {0}), catalog(), renderer()), "pendulum_zero");
}

// A robot in its colours: the base's STL in the URDF's named material "steel" (0.2, 0.3, 0.8),
// the arm's DAE in its own orange material (0.9, 0.3, 0.1); the default camera on the pose.
TEST(Golden, ColoursOfTheUrdfAndOfADaeMaterial) {
  const test::RosPackageTree tree = test::writeRosPackageTree("colours");
  const model::ModelCatalog withPath(APPELL_SOURCE_DIR "/models", {tree.workspace});
  const render::Image image =
      api::renderImage({{"model", tree.urdfPath}, {"q", {0.3}}, {"width", 400}, {"height", 300}}, withPath, renderer());
  int blue = 0, orange = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const std::uint8_t* p = image.pixel(x, y);
      blue += p[2] > p[0] + 60 && p[2] > p[1] + 30;
      orange += p[0] > p[1] + 60 && p[0] > p[2] + 80;
    }
  EXPECT_GT(blue, 2000);
  EXPECT_GT(orange, 2000);
  expectMatchesGolden(image, "demo_colours");
  fs::remove_all(tree.root);
}

// URDF alpha: a half-transparent blue box in front of an opaque red one lets the red through
// (purple where they overlap, as the page's three.js draws it); an alpha-0 green box is not drawn.
TEST(Golden, TranslucentAndInvisibleUrdfColours) {
  const std::string inertial = R"(<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>)";
  const auto box = [](const std::string& xyz, const std::string& material, const std::string& rgba) {
    return "<visual><origin xyz=\"" + xyz + "\"/><geometry><box size=\"0.3 0.3 0.3\"/></geometry><material name=\"" + material +
           "\"><color rgba=\"" + rgba + "\"/></material></visual>";
  };
  const std::string urdf = "<robot name=\"glass\"><link name=\"base_link\">" + box("-0.3 0 0", "red", "0.9 0.1 0.1 1") +
                           "</link><link name=\"arm\">" + inertial + box("0.3 0 0", "glass", "0.2 0.3 0.9 0.5") +
                           box("0 0.6 0", "hidden", "0.1 0.9 0.1 0") +
                           "</link><joint name=\"turn\" type=\"revolute\"><parent link=\"base_link\"/><child link=\"arm\"/>"
                           "<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint></robot>";
  // From +x (azimuth 0), level: the blue box is the nearer one and covers the red one.
  const json request = {{"urdf", urdf}, {"q", {0.0}}, {"width", 400}, {"height", 300}, {"grid", false},
                        {"camera", {{"azimuth", 0}, {"elevation", 0}, {"distance", 2.5}, {"target", {0, 0, 0}}}}};
  const render::Image image = api::renderImage(request, catalog(), renderer());
  int purple = 0, blue = 0, green = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const std::uint8_t* p = image.pixel(x, y);
      purple += p[0] > p[1] + 15 && p[2] > p[0] + 30;  // (75, 50, 140): the red through the blue
      blue += p[2] > p[0] + 80 && p[1] > p[0];         // (79, 94, 179): the blue over the background
      green += p[1] > p[0] + 40 && p[1] > p[2] + 40;
      EXPECT_EQ(p[3], 255) << "the image stays opaque";
    }
  EXPECT_GT(purple, 3000);
  EXPECT_GT(blue, 300);  // the blue box's rim, where no red is behind it
  EXPECT_EQ(green, 0);
  expectMatchesGolden(image, "translucent_colours");
}

// Camera given in full, link frames and a sensor marker drawn on top.
TEST(Golden, FanucFramesAxesAndSensor) {
  json request = poseRequest("fanuc_lrmate200ic5h", {0.4, 0.5, -0.3, 0.6, 1.0});
  request["camera"] = {{"azimuth", -35}, {"elevation", 28}, {"distance", 1.9}, {"target", {0.2, 0, 0.45}}};
  request["frames_axes"] = true;
  request["sensor"] = {{"link", "flange"}, {"point", {0.01, 0, 0}}};
  request["background"] = {0.95, 0.95, 0.95};
  expectMatchesGolden(api::renderImage(request, catalog(), renderer()), "fanuc_frames_axes");
}

// ---------------------------------------------------------------------------------------------
// Determinism: the same scene gives the same pixels, frame after frame and context after context.

TEST(Determinism, RenderingTwiceGivesIdenticalPixels) {
  const json request = poseRequest("fanuc_lrmate200ic5h", {0.2, 0.4, 1.1, -0.5, 0.3});
  const render::Image first = api::renderImage(request, catalog(), renderer());
  const render::Image second = api::renderImage(request, catalog(), renderer());
  EXPECT_TRUE(first == second);
  render::Renderer another;
  EXPECT_TRUE(api::renderImage(request, catalog(), another) == first);
  // A different size in between (framebuffers re-made) does not change the next frame either.
  api::renderImage(poseRequest("pendulum", {1.0}), catalog(), renderer());
  EXPECT_TRUE(api::renderImage(request, catalog(), renderer()) == first);
}

// One Renderer shared by threads (frames drawn one at a time) and one Renderer per thread (in
// parallel) give the pixels of a single thread.
TEST(Determinism, ThreadsSharingARendererOrEachWithItsOwnGetTheSamePixels) {
  const json request = poseRequest("fanuc_lrmate200ic5h", {0.2, 0.4, 1.1, -0.5, 0.3});
  const render::Image expected = api::renderImage(request, catalog(), renderer());
  std::vector<render::Image> shared(3), own(3);
  std::vector<std::thread> threads;
  for (int k = 0; k < 3; ++k) {
    threads.emplace_back([&, k] { shared[k] = api::renderImage(request, catalog(), renderer()); });
    threads.emplace_back([&, k] {
      render::Renderer mine;
      own[k] = api::renderImage(request, catalog(), mine);
    });
  }
  for (std::thread& t : threads) t.join();
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(shared[k] == expected) << k;
    EXPECT_TRUE(own[k] == expected) << k;
  }
}

TEST(Determinism, TheDriverIsLlvmpipeWithACoreProfile) {
  EXPECT_NE(renderer().glRenderer().find("llvmpipe"), std::string::npos) << renderer().glRenderer();
  EXPECT_NE(renderer().glVersion().find("Core Profile"), std::string::npos) << renderer().glVersion();
}

// ---------------------------------------------------------------------------------------------
// Silhouettes move where the kinematics say

struct Centroid {
  double x = 0, y = 0;
  long long count = 0;
};

template <typename Predicate>
Centroid centroidOf(const render::Image& image, Predicate inside) {
  Centroid c;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      if (inside(image.pixel(x, y))) c.x += x + 0.5, c.y += y + 0.5, ++c.count;
  if (c.count) c.x /= c.count, c.y /= c.count;
  return c;
}

bool isRed(const std::uint8_t* p) { return p[0] > 90 && p[0] > p[1] + 50 && p[0] > p[2] + 50; }

struct Robot {
  std::shared_ptr<const engine::Model> model;
  std::vector<render::PreparedVisual> visuals;
};

Robot robot(const std::string& id) { return {catalog().model(id), render::prepareVisuals(*catalog().visuals(id))}; }

// The pendulum's red bar (centre 0.3 m from the axis along the arm's x) lies along world +x at
// q = 0 and along +y at q = π/2; its pixels follow the projection of its centre. With the
// default camera (azimuth −60°, framing both poses) +x runs to the right and toward the viewer,
// +y to the right and away (up the image): the two centroids differ in both image coordinates.
TEST(Silhouette, PendulumBarTurnsFromXToY) {
  const Robot pendulum = robot("pendulum");
  render::SceneOptions options;
  options.framedPoses = {Eigen::VectorXd::Constant(1, 0.0), Eigen::VectorXd::Constant(1, kPi / 2)};
  options.camera.distance = 3;  // far enough that the bar's pixel centroid is its centre's projection
  const render::Scene atZero = render::buildScene(*pendulum.model, pendulum.visuals, options.framedPoses[0], options);
  const render::Scene atQuarter = render::buildScene(*pendulum.model, pendulum.visuals, options.framedPoses[1], options);
  const Centroid a = centroidOf(renderer().render(atZero, 400, 300), isRed);
  const Centroid b = centroidOf(renderer().render(atQuarter, 400, 300), isRed);
  ASSERT_GT(a.count, 200);
  ASSERT_GT(b.count, 200);
  const Eigen::Vector3d expectA = atZero.project({0.3, 0, 0}, 400, 300), expectB = atQuarter.project({0, 0.3, 0}, 400, 300);
  EXPECT_NEAR(a.x, expectA.x(), 6);
  EXPECT_NEAR(a.y, expectA.y(), 6);
  EXPECT_NEAR(b.x, expectB.x(), 6);
  EXPECT_NEAR(b.y, expectB.y(), 6);
  EXPECT_GT((Eigen::Vector2d(b.x, b.y) - Eigen::Vector2d(a.x, a.y)).norm(), 40);
  EXPECT_LT(b.y, a.y - 20);  // +y is farther from this camera: higher in the image
}

// FANUC joint 3 (axis −y, through the elbow) turned by π/2 lifts the forearm (links 3–5) from
// horizontal along +x to vertical: the forearm's pixels rise. Only the forearm's objects are
// kept in the scene, so every non-background pixel is the forearm's.
TEST(Silhouette, FanucJointThreeLiftsTheForearm) {
  const Robot fanuc = robot("fanuc_lrmate200ic5h");
  render::SceneOptions options;
  options.grid = false;
  options.camera.azimuth = -90;  // from the side (−y): the forearm moves in the image plane
  options.camera.elevation = 0;
  options.camera.target = Eigen::Vector3d(0.25, 0, 0.75);
  options.camera.distance = 1.5;
  const auto forearmOnly = [](render::Scene scene) {
    std::erase_if(scene.objects, [](const render::SceneObject& o) {
      return o.link != "link_3" && o.link != "link_4" && o.link != "link_5";
    });
    return scene;
  };
  Eigen::VectorXd q = Eigen::VectorXd::Zero(5);
  const render::Scene flat = forearmOnly(render::buildScene(*fanuc.model, fanuc.visuals, q, options));
  q(2) = kPi / 2;
  const render::Scene raised = forearmOnly(render::buildScene(*fanuc.model, fanuc.visuals, q, options));
  ASSERT_EQ(flat.objects.size(), 3u);
  const auto notBackground = [&](const std::uint8_t* p) {
    const Eigen::Vector3f bg = 255.0f * flat.background;
    return std::abs(p[0] - bg.x()) + std::abs(p[1] - bg.y()) + std::abs(p[2] - bg.z()) > 12;
  };
  const Centroid a = centroidOf(renderer().render(flat, 400, 300), notBackground);
  const Centroid b = centroidOf(renderer().render(raised, 400, 300), notBackground);
  ASSERT_GT(a.count, 300);
  ASSERT_GT(b.count, 300);
  // Where the wrist (link_4's origin) goes, by forward kinematics.
  engine::Data data(*fanuc.model);
  const auto wrist = [&](const Eigen::VectorXd& qq) {
    engine::forwardKinematics(*fanuc.model, data, engine::toJointValues(*fanuc.model, qq));
    for (const engine::Frame& f : fanuc.model->frames)
      if (f.name == "link_4") return Eigen::Vector3d((data.bodyPose[f.body] * f.placement).translation());
    return Eigen::Vector3d(Eigen::Vector3d::Constant(NAN));
  };
  const Eigen::Vector3d wristFlat = wrist(Eigen::VectorXd::Zero(5)), wristRaised = wrist(q);
  EXPECT_GT(wristRaised.z(), wristFlat.z() + 0.2);  // the kinematics agree: the wrist goes up (by 0.245 m)
  const double rise = a.y - b.y;                     // px, image y points down
  const double expectedRise = flat.project(wristFlat, 400, 300).y() - raised.project(wristRaised, 400, 300).y();
  EXPECT_GT(rise, 30);
  EXPECT_GT(rise, 0.3 * expectedRise);
  EXPECT_LT(b.x, a.x - 10);  // and it comes back over the elbow, toward −x (the image's left from −y)
}

// ---------------------------------------------------------------------------------------------
// The abstract scene

TEST(Scene, VisualsSitAtBodyPoseTimesPlacementTimesOrigin) {
  const Robot pendulum = robot("pendulum");
  const render::Scene scene = render::buildScene(*pendulum.model, pendulum.visuals, Eigen::VectorXd::Constant(1, kPi / 2));
  ASSERT_EQ(scene.objects.size(), 2u);
  for (const render::SceneObject& o : scene.objects) {
    if (o.link == "arm") {
      EXPECT_TRUE(o.pose.translation().isApprox(Eigen::Vector3d(0, 0.3, 0), 1e-12)) << o.pose.translation().transpose();
      EXPECT_TRUE((o.pose.linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
      EXPECT_NEAR(o.color.x(), 0.80f, 1e-6);
    } else {
      EXPECT_EQ(o.link, "base");  // fixed to the base: placement × origin only
      EXPECT_TRUE(o.pose.translation().isApprox(Eigen::Vector3d(0, 0, -0.06), 1e-12));
    }
  }
}

TEST(Scene, TheReachSphereHoldsEveryVertexInEveryPose) {
  for (const std::string id : {"fanuc_lrmate200ic5h", "pendulum", "planar_2r", "scara"}) {
    const Robot r = robot(id);
    std::mt19937 random(7);
    for (int trial = 0; trial < 100; ++trial) {
      Eigen::VectorXd q(r.model->nq);
      for (int i = 0; i < q.size(); ++i) {
        const engine::JointLimits& l = r.model->limits[i];
        const double lo = std::isfinite(l.lower) ? l.lower : -kPi, hi = std::isfinite(l.upper) ? l.upper : kPi;
        q(r.model->documentIndex[i]) = std::uniform_real_distribution<double>(lo, hi)(random);
      }
      const render::Scene scene = render::buildScene(*r.model, r.visuals, q);
      for (const render::SceneObject& o : scene.objects)
        for (const Eigen::Vector3f& v : o.mesh->positions)
          ASSERT_LE(((o.pose * v.cast<double>()) - scene.reach.center).norm(), scene.reach.radius + 1e-9) << id << " " << o.name;
    }
  }
}

// Every vertex drawn is in the picture, from any azimuth and for any aspect, and some reach
// the edge of a 6 % margin: the camera frames the pose, not the whole reach. With two framed
// poses both are in view.
TEST(Scene, TheDefaultCameraFramesTheDrawnPoses) {
  const Robot fanuc = robot("fanuc_lrmate200ic5h");
  Eigen::VectorXd folded(5), stretched = Eigen::VectorXd::Zero(5);
  folded << 0.5, 0.4, 0.9, -0.6, 0;
  stretched(1) = -0.8;
  for (double azimuth : {-150.0, -60.0, 0.0, 90.0})
    for (double aspect : {0.5, 4.0 / 3.0, 2.5}) {
      render::SceneOptions options;
      options.camera.azimuth = azimuth;
      options.aspect = aspect;
      const int height = 300, width = static_cast<int>(std::lround(300 * aspect));
      const auto extent = [&](const render::Scene& scene, const Eigen::VectorXd& q) {
        // The largest |x| and |y| of a vertex from the image centre, as a fraction of the half-size.
        const render::Scene at = render::buildScene(*fanuc.model, fanuc.visuals, q);
        double most = 0;
        for (const render::SceneObject& o : at.objects)
          for (const Eigen::Vector3f& v : o.mesh->positions) {
            const Eigen::Vector3d image = scene.project(o.pose * v.cast<double>(), width, height);
            EXPECT_GT(image.z(), scene.camera.nearPlane);
            most = std::max({most, std::abs(image.x() / width * 2 - 1), std::abs(image.y() / height * 2 - 1)});
          }
        return most;
      };
      const render::Scene one = render::buildScene(*fanuc.model, fanuc.visuals, folded, options);
      EXPECT_LE(extent(one, folded), 0.94 + 1e-6) << azimuth << " " << aspect;
      EXPECT_GE(extent(one, folded), 0.85) << azimuth << " " << aspect;
      options.framedPoses = {folded, stretched};
      const render::Scene both = render::buildScene(*fanuc.model, fanuc.visuals, folded, options);
      EXPECT_LE(extent(both, folded), 0.94 + 1e-6);
      EXPECT_LE(extent(both, stretched), 0.94 + 1e-6);
    }
}

// A robot without visuals is drawn as its link frames: the camera frames a box of a quarter of
// the reach around them instead of closing in on a point.
TEST(Scene, ARobotWithoutVisualsIsFramedFromADistance) {
  const engine::Model model = model::loadUrdf(test::pendulumUrdf(1.0, 0.3, 0.2));
  render::SceneOptions options;
  options.frameAxes = true;
  const render::Scene scene = render::buildScene(model, std::vector<render::PreparedVisual>{}, Eigen::VectorXd::Zero(1), options);
  EXPECT_GT(scene.camera.distance, 0.5 * scene.reach.radius);
  EXPECT_TRUE(std::isfinite(scene.camera.distance));
}

TEST(Scene, FrameAxesSensorAndGridAreOptional) {
  const Robot fanuc = robot("fanuc_lrmate200ic5h");
  render::SceneOptions options;
  const render::Scene plain = render::buildScene(*fanuc.model, fanuc.visuals, Eigen::VectorXd::Zero(5), options);
  EXPECT_EQ(plain.objects.size(), fanuc.visuals.size());
  EXPECT_FALSE(plain.lines.empty());
  options.frameAxes = true;
  options.grid = false;
  options.sensor = render::SensorMarker{"flange", Eigen::Vector3d(0.01, 0, 0)};
  const render::Scene full = render::buildScene(*fanuc.model, fanuc.visuals, Eigen::VectorXd::Zero(5), options);
  EXPECT_TRUE(full.lines.empty());
  EXPECT_EQ(full.objects.size(), fanuc.visuals.size() + 3 * fanuc.model->frames.size() + 1);
  const render::SceneObject& sensor = full.objects.back();
  EXPECT_EQ(sensor.name, "sensor");
  EXPECT_TRUE(sensor.overlay);
  // The flange is 0.02 m beyond joint 5 at (0.475, 0, 0.705) at q = 0.
  EXPECT_TRUE(sensor.pose.translation().isApprox(Eigen::Vector3d(0.505, 0, 0.705), 1e-9)) << sensor.pose.translation().transpose();
}

TEST(Scene, WrongJointCountOrUnknownSensorLinkIsRefused) {
  const Robot fanuc = robot("fanuc_lrmate200ic5h");
  try {
    render::buildScene(*fanuc.model, fanuc.visuals, Eigen::VectorXd::Zero(3));
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected 5 joint values"), std::string::npos) << e.what();
  }
  render::SceneOptions options;
  options.sensor = render::SensorMarker{"no_such_link"};
  EXPECT_THROW(render::buildScene(*fanuc.model, fanuc.visuals, Eigen::VectorXd::Zero(5), options), std::invalid_argument);
}

TEST(Scene, CreasedNormalsKeepBoxEdgesSharpAndSmoothCylinders) {
  const auto box = render::drawMesh(model::boxMesh({1, 2, 3}));
  ASSERT_EQ(box->positions.size(), 36u);
  for (std::size_t i = 0; i < box->normals.size(); ++i) {
    // Every corner's normal is its face's: one axis, unit length.
    EXPECT_NEAR(box->normals[i].cwiseAbs().maxCoeff(), 1.0f, 1e-6f);
    EXPECT_NEAR(box->normals[i].norm(), 1.0f, 1e-6f);
  }
  const auto cylinder = render::drawMesh(model::cylinderMesh(0.5, 1.0, 32));
  int radial = 0;
  for (std::size_t i = 0; i < cylinder->positions.size(); ++i) {
    const Eigen::Vector3f& p = cylinder->positions[i];
    const Eigen::Vector3f& n = cylinder->normals[i];
    if (std::abs(n.z()) > 0.5f) continue;  // caps
    // The side's normals point straight out from the axis, as on a real cylinder.
    EXPECT_NEAR(n.x(), p.x() / 0.5f, 1e-5f);
    EXPECT_NEAR(n.y(), p.y() / 0.5f, 1e-5f);
    ++radial;
  }
  EXPECT_GT(radial, 0);
}

// ---------------------------------------------------------------------------------------------
// Image sizes and PNG

TEST(ImageSize, TheRendererRefusesSizesOutsideOneTo4096) {
  const Robot pendulum = robot("pendulum");
  const render::Scene scene = render::buildScene(*pendulum.model, pendulum.visuals, Eigen::VectorXd::Zero(1));
  const auto message = [&](int w, int h) {
    try {
      renderer().render(scene, w, h);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message(0, 300), "image width 0 is out of range: expected 1..4096 pixels");
  EXPECT_EQ(message(400, 100000), "image height 100000 is out of range: expected 1..4096 pixels");
  EXPECT_EQ(message(-5, 10), "image width -5 is out of range: expected 1..4096 pixels");
  const render::Image tiny = renderer().render(scene, 1, 1);
  EXPECT_EQ(tiny.rgba.size(), 4u);
}

TEST(Png, EncodeDecodeRoundTripsRgbaAndRgb) {
  render::Image image(7, 5);
  for (std::size_t i = 0; i < image.rgba.size(); ++i) image.rgba[i] = static_cast<std::uint8_t>(i * 37 % 256);
  const std::string bytes = render::encodePng(image);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_TRUE(render::decodePng(bytes) == image);
  EXPECT_TRUE(render::decodePng(render::encodePng(image, render::PngChannels::kRgba, {}, render::PngCompression::kSmall)) == image);
  const render::Image rgb = render::decodePng(render::encodePng(image, render::PngChannels::kRgb));
  for (std::size_t i = 0; i < image.rgba.size(); ++i) EXPECT_EQ(rgb.rgba[i], i % 4 == 3 ? 255 : image.rgba[i]);
  const fs::path path = outputDir() / "roundtrip.png";
  render::writePng(path.string(), image);
  EXPECT_TRUE(render::readPng(path.string()) == image);
}

TEST(Png, SizeLimitsAndBadBytesGiveClearErrors) {
  render::Image wide(5000, 1);
  try {
    render::encodePng(wide);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "image width 5000 is out of range: expected 1..4096 pixels");
  }
  EXPECT_NO_THROW(render::encodePng(wide, render::PngChannels::kRgba, {8192, 8192}));
  EXPECT_THROW(render::encodePng(render::Image{}), std::invalid_argument);  // 0 × 0
  EXPECT_THROW(render::Image(0, 3), std::invalid_argument);
  EXPECT_THROW(render::decodePng("not a png"), std::runtime_error);
  EXPECT_THROW(render::decodePng(render::encodePng(wide, render::PngChannels::kRgba, {8192, 8192})), std::invalid_argument);
  EXPECT_THROW(render::writePng("/nonexistent-dir/x.png", render::Image(2, 2)), std::runtime_error);
}

// ---------------------------------------------------------------------------------------------
// Contact sheets and the bitmap font

TEST(ContactSheet, TilesFramesWithTheirLabels) {
  std::vector<render::Image> frames(5, render::Image(100, 80, 200, 200, 200));
  std::vector<std::string> labels = {"t = 0.000 s", "t = 0.1 s", "2", "3", "4"};
  const render::Image sheet = render::contactSheet(frames, labels);
  // 5 frames: 3 columns, 2 rows, 4 px gaps.
  EXPECT_EQ(sheet.width, 3 * 100 + 4 * 4);
  EXPECT_EQ(sheet.height, 2 * 80 + 3 * 4);
  // The first label is written in dark pixels inside its white box; the last row's empty slot stays the sheet colour.
  int dark = 0;
  for (int y = 4; y < 4 + 12; ++y)
    for (int x = 4; x < 4 + render::textWidth(labels[0]) + 4; ++x) dark += sheet.pixel(x, y)[0] < 60;
  EXPECT_GT(dark, 40);
  EXPECT_EQ(sheet.pixel(sheet.width - 20, sheet.height - 20)[0], 60);
  // A sheet too large for the limits is scaled down to fit.
  const render::SheetLayout layout = render::contactSheetLayout(100, 800, 600);
  EXPECT_EQ(layout.columns, 10);
  EXPECT_LE(layout.columns * layout.tileWidth + 11 * render::kSheetGap, 4096);
  EXPECT_LE(layout.rows * layout.tileHeight + 11 * render::kSheetGap, 4096);
  EXPECT_THROW(render::contactSheet({}, {}), std::invalid_argument);
  EXPECT_THROW(render::contactSheet(frames, {"one"}), std::invalid_argument);
}

TEST(ContactSheet, EveryDigitHasItsOwnGlyph) {
  std::vector<render::Image> glyphs;
  for (char c : std::string("0123456789.-=st")) {
    render::Image cell(6, 8, 255, 255, 255);
    render::drawText(cell, 0, 0, std::string(1, c), 1, 0, 0, 0);
    for (const render::Image& other : glyphs) EXPECT_FALSE(other == cell) << c;
    glyphs.push_back(cell);
  }
}

// ---------------------------------------------------------------------------------------------
// The render request (what POST /api/v1/render will call)

api::ApiError renderError(const json& request) {
  try {
    api::renderImage(request, catalog(), renderer());
  } catch (const api::ApiError& e) {
    return e;
  }
  return {0, "none", "", "no error"};
}

TEST(RenderRequest, RenderPngGivesAPngOfTheRequestedSize) {
  json request = poseRequest("pendulum", {0.5});
  request["width"] = 64;
  request["height"] = 48;
  const render::Image image = render::decodePng(api::renderPng(request, catalog()).png);
  EXPECT_EQ(image.width, 64);
  EXPECT_EQ(image.height, 48);
  // Inline URDF text draws the same picture (the pendulum has primitives only, no mesh files).
  std::ifstream urdf(APPELL_SOURCE_DIR "/models/pendulum/pendulum.urdf");
  json inline_ = request;
  inline_.erase("model");
  inline_["urdf"] = std::string(std::istreambuf_iterator<char>(urdf), {});
  EXPECT_TRUE(api::renderImage(inline_, catalog(), renderer()) == api::renderImage(request, catalog(), renderer()));
}

TEST(RenderRequest, BadInputNamesTheField) {
  const auto check = [](json request, int status, const std::string& field, const std::string& words) {
    const api::ApiError e = renderError(request);
    EXPECT_EQ(e.status, status) << request.dump() << ": " << e.what();
    EXPECT_EQ(e.field, field) << request.dump() << ": " << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  };
  const json ok = poseRequest("fanuc_lrmate200ic5h", {0, 0, 0, 0, 0});
  const auto with = [&](const json& patch) {
    json r = ok;
    r.merge_patch(patch);
    return r;
  };
  check(json{{"model", "nope"}, {"q", {0}}}, 404, "/model", "no bundled model");
  check(json{{"model", "fanuc_lrmate200ic5h"}}, 400, "/q", "missing");
  check(with({{"q", {0, 0, 0}}}), 422, "/q", "expected 5 values");
  check(with({{"width", 0}}), 422, "/width", "1..4096");
  check(with({{"height", 100000}}), 422, "/height", "got 100000");
  check(with({{"width", 1.5}}), 400, "/width", "integer");
  check(with({{"camera", {{"elevation", 90}}}}), 422, "/camera/elevation", "(-90, 90)");
  check(with({{"camera", {{"distance", -1}}}}), 422, "/camera/distance", "in (0, 1000000.0] m");
  check(with({{"camera", {{"target", {1, 2}}}}}), 422, "/camera/target", "expected 3");
  check(with({{"background", {2, 0, 0}}}), 422, "/background/0", "[0, 1]");
  check(with({{"frames_axes", "yes"}}), 400, "/frames_axes", "true or false");
  check(with({{"sensor", {{"link", "wrist"}}}}), 422, "/sensor/link", "no link named");
  check(with({{"widht", 100}}), 400, "/widht", "did you mean \"width\"?");
  check(with({{"camera", {{"azimut", 30}}}}), 400, "/camera/azimut", "did you mean \"azimuth\"?");
  check(with({{"sensor", {{"link", "link_5"}, {"pont", {0, 0, 0}}}}}), 400, "/sensor/pont", "did you mean \"point\"?");
}

// ---------------------------------------------------------------------------------------------
// `appell render`

struct CliRun {
  int status;
  std::string out, err;
};

CliRun run(const std::string& arguments) {
  const fs::path err = outputDir() / "stderr.txt";
  const std::string command = std::string(APPELL_BINARY) + " " + arguments + " 2>" + err.string();
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return {-1, "", ""};
  std::string out;
  std::array<char, 4096> buffer;
  for (std::size_t n; (n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0;) out.append(buffer.data(), n);
  const int status = pclose(pipe);
  std::ifstream in(err);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out, std::string(std::istreambuf_iterator<char>(in), {})};
}

TEST(RenderCli, RendersOnePose) {
  const fs::path out = outputDir() / "pose.png";
  const CliRun r = run("render --model fanuc_lrmate200ic5h --q '0, +0.3, 0.5,0,0' --width 320 --height 200 "
                       "--camera -50,25,2.2,0.2,0,0.4 --frames-axes --background 1,1,1 --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const render::Image image = render::readPng(out.string());
  EXPECT_EQ(image.width, 320);
  EXPECT_EQ(image.height, 200);
  EXPECT_EQ(image.pixel(0, 0)[0], 255);  // the white background
  // The same as the request through the API.
  json request = {{"model", "fanuc_lrmate200ic5h"}, {"q", {0, 0.3, 0.5, 0, 0}}, {"width", 320}, {"height", 200},
                  {"camera", {{"azimuth", -50}, {"elevation", 25}, {"distance", 2.2}, {"target", {0.2, 0, 0.4}}}},
                  {"frames_axes", true}, {"background", {1, 1, 1}}};
  EXPECT_TRUE(api::renderImage(request, catalog(), renderer()) == image);
}

TEST(RenderCli, RendersATrajectoryAndItsContactSheet) {
  const fs::path dir = outputDir() / "sequence";
  const CliRun r = run("render --preset negrean2015 --frames 4 --width 160 --height 120 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.err;
  for (int k = 0; k < 4; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%03d.png", k);
    const render::Image frame = render::readPng((dir / name).string());
    EXPECT_EQ(frame.width, 160);
    EXPECT_EQ(frame.height, 120);
  }
  const render::Image sheet = render::readPng((dir / "contact_sheet.png").string());
  EXPECT_EQ(sheet.width, 2 * 160 + 3 * 4);
  EXPECT_EQ(sheet.height, 2 * 120 + 3 * 4);
  // The first and last frames differ (joint 3 turned by π).
  EXPECT_FALSE(render::readPng((dir / "frame_000.png").string()) == render::readPng((dir / "frame_003.png").string()));
  // A request file works the same way.
  const fs::path requestFile = outputDir() / "request.json";
  std::ofstream(requestFile) << json{{"preset", "negrean2015"}}.dump();
  const CliRun fromFile = run("render --request " + requestFile.string() + " --frames 4 --width 160 --height 120 --out " +
                              (outputDir() / "sequence2").string());
  ASSERT_EQ(fromFile.status, 0) << fromFile.err;
  EXPECT_TRUE(render::readPng((outputDir() / "sequence2" / "frame_002.png").string()) ==
              render::readPng((dir / "frame_002.png").string()));
}

// The report the README shows (renders/negrean2015/) is what `appell report` writes now: the
// page and the plots to the byte, the poses by pixels (within the goldens' tolerance).
TEST(RenderCli, TheCommittedReportIsTheGeneratorsOutput) {
  const fs::path committed = fs::path(APPELL_SOURCE_DIR) / "renders" / "negrean2015";
  const fs::path fresh = outputDir() / "report";
  fs::remove_all(fresh);
  const CliRun r = run("report --preset negrean2015 --out " + fresh.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const auto bytes = [](const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  int files = 0;
  for (const auto& entry : fs::directory_iterator(fresh)) {
    const fs::path name = entry.path().filename();
    SCOPED_TRACE(name.string() + " (renew with: build/appell report --preset negrean2015 --out renders/negrean2015)");
    ASSERT_TRUE(fs::exists(committed / name));
    ++files;
    if (name.extension() != ".png") {
      EXPECT_TRUE(bytes(committed / name) == bytes(entry.path()));
      continue;
    }
    const render::Image expected = render::readPng((committed / name).string()), actual = render::readPng(entry.path().string());
    ASSERT_EQ(expected.width, actual.width);
    ASSERT_EQ(expected.height, actual.height);
    EXPECT_LE(compare(expected, actual, kChannelTolerance).mismatchedFraction(), kMismatchAllowance);
  }
  EXPECT_EQ(files, std::distance(fs::directory_iterator(committed), fs::directory_iterator()));
  EXPECT_GE(files, 10);
}

TEST(RenderCli, PackagePathFindsTheMeshesOfAWorkspaceElsewhere) {
  const test::RosPackageTree tree = test::writeRosPackageTree("render_package_path");
  const fs::path out = outputDir() / "package_path.png";
  const std::string pose = "render --urdf " + tree.urdfPath + " --q 0.3 --width 200 --height 150 --out " + out.string();
  const CliRun found = run(pose + " --package-path " + tree.workspace);
  ASSERT_EQ(found.status, 0) << found.err;
  EXPECT_EQ(found.err, "");
  const model::ModelCatalog withPath(APPELL_SOURCE_DIR "/models", {tree.workspace});
  const json request = {{"model", tree.urdfPath}, {"q", {0.3}}, {"width", 200}, {"height", 150}};
  EXPECT_TRUE(api::renderImage(request, withPath, renderer()) == render::readPng(out.string()));

  const CliRun lost = run(pose);
  EXPECT_EQ(lost.status, 0) << lost.err;
  EXPECT_NE(lost.err.find("appell render: warning: link 'arm': mesh URI package://demo_description/meshes/arm.dae"),
            std::string::npos)
      << lost.err;
  // A package path that is not there is said to be so; a flag in its place is not taken for it.
  const CliRun nowhere = run(pose + " --package-path /no/such/workspace");
  EXPECT_NE(nowhere.err.find("appell: warning: --package-path /no/such/workspace: no such folder"), std::string::npos) << nowhere.err;
  const CliRun swallowed = run("render --urdf " + tree.urdfPath + " --q 0.3 --package-path --out " + out.string());
  EXPECT_EQ(swallowed.status, 2) << swallowed.err;
  // The report says what its pictures lack too (it drew the boxes without a word).
  const fs::path requestFile = outputDir() / "package_path_request.json";
  std::ofstream(requestFile) << json{{"model", tree.urdfPath},
                                 {"trajectory", {{"type", "polynomial"}, {"degree", 5}, {"duration", 1}, {"start", {0}}, {"goal", {1}}}}}
                                .dump();
  const CliRun report = run("report --request " + requestFile.string() + " --out " + (outputDir() / "package_path_report").string());
  EXPECT_EQ(report.status, 0) << report.err;
  EXPECT_NE(report.err.find("appell report: warning: link 'arm': mesh URI package://demo_description/meshes/arm.dae"),
            std::string::npos)
      << report.err;
  fs::remove_all(tree.root);
}

TEST(RenderCli, ChainAndLockedFlagsAreTheRequestsKeys) {
  const std::string urdf = test::writeTempUrdf(test::humanoidUrdf(), "render_chain");
  const fs::path out = outputDir() / "chain.png";
  const CliRun r = run("render --urdf " + urdf + " --chain torso,left_link_7 --locked head_pan=0.8,right_j4=-1.2 "
                       "--q 0.1,0.2,0.3,0.4,0.5,0.6,0.7 --width 200 --height 150 --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const json request = {{"model", urdf},
                        {"chain", {{"root", "torso"}, {"tip", "left_link_7"}}},
                        {"locked", {{"head_pan", 0.8}, {"right_j4", -1.2}}},
                        {"q", {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7}},
                        {"width", 200},
                        {"height", 150}};
  EXPECT_TRUE(api::renderImage(request, catalog(), renderer()) == render::readPng(out.string()));
  const CliRun bad = run("render --urdf " + urdf + " --chain torso --q 0 --out " + out.string());
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("--chain: expected ROOT,TIP"), std::string::npos) << bad.err;
  const CliRun unknown = run("render --urdf " + urdf + " --chain torso,left_link_7 --locked elbow=1 --q 0 --out " + out.string());
  EXPECT_EQ(unknown.status, 2);
  EXPECT_EQ(unknown.err.rfind("appell render: --locked: /locked/elbow: ", 0), 0u) << unknown.err;
  EXPECT_NE(unknown.err.find("locked: no joint named 'elbow'"), std::string::npos) << unknown.err;
  fs::remove(urdf);
}

TEST(RenderCli, BadInputGivesOneLineOnStandardErrorAndStatusTwo) {
  const std::string out = (outputDir() / "bad.png").string();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"render --model nope --q 0 --out " + out, "no bundled model"},
      {"render --model fanuc_lrmate200ic5h --q 0,0 --out " + out, "--q: expected 5 values"},
      {"render --model pendulum --q 0 --width 0 --out " + out, "--width: expected an image width of 1..4096"},
      {"render --model pendulum --q 0 --height 100000 --out " + out, "--height: expected an image height of 1..4096"},
      {"render --model pendulum --q 0", "--out is required"},
      {"render --model pendulum --q 0 --out /nonexistent-dir/pose.png", "cannot write"},
      {"render --model pendulum --q zero --out " + out, "--q: expected comma-separated finite decimal numbers"},
      {"render --model pendulum --q 0x10 --out " + out, "--q: expected comma-separated finite decimal numbers"},  // strtod read 16
      {"render --model pendulum --q +-1 --out " + out, "--q: expected comma-separated finite decimal numbers"},
      {"render --model pendulum --q 0 --camera 1,2 --out " + out, "--camera"},
      {"render --model pendulum --q 0 --wide --out " + out, "unknown argument"},
      {"render --urdf /nonexistent.urdf --q 0 --out " + out, "--urdf: no file"},
      {"render --preset nope --frames 3 --out " + out, "--preset: no preset"},
      {"render --preset negrean2015 --frames 0 --out " + out, "--frames: expected 1..1000"},
      {"render --preset negrean2015 --out " + out, "--frames N is required"},
  };
  for (const auto& [arguments, words] : cases) {
    const CliRun r = run(arguments);
    EXPECT_EQ(r.status, 2) << arguments << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << arguments << "\n" << r.err;
    EXPECT_EQ(r.err.rfind("appell render: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(words), std::string::npos) << arguments << "\n" << r.err;
  }
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace appell
