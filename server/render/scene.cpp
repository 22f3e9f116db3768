#include "render/scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <stdexcept>

#include "engine/data.hpp"
#include "engine/forward_kinematics.hpp"

namespace appell::render {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

Eigen::Vector3f toFloat(const Eigen::Vector3d& v) { return v.cast<float>(); }

// World pose of a link frame: T_W(body) × placement, or the placement alone for the base.
Eigen::Isometry3d linkPose(const engine::Frame& frame, const std::vector<Eigen::Isometry3d>& bodyPose) {
  return frame.body < 0 ? frame.placement : bodyPose[frame.body] * frame.placement;
}

// A point of joint i's axis at q = 0, fixed in both the parent and the child body for a revolute
// joint (the point nearest the body origin); the body origin for a prismatic joint.
Eigen::Vector3d jointAnchor(const engine::Model& model, int i) {
  const Eigen::Vector3d origin = model.pose0[i].translation();
  if (model.jointType[i] == engine::JointType::kPrismatic) return origin;
  const Eigen::Vector3d k = model.jointTwist[i].head<3>().normalized(), v = model.jointTwist[i].tail<3>();
  // v = p × k for a point p of the axis, so k × v is the axis point nearest the base origin.
  const Eigen::Vector3d p = k.cross(v);
  return p + k * k.dot(origin - p);
}

// The largest |q| a prismatic joint may take (0 for revolute joints and unlimited travel).
double travel(const engine::Model& model, int i) {
  if (model.jointType[i] != engine::JointType::kPrismatic) return 0;
  double t = 0;
  for (double bound : {model.limits[i].lower, model.limits[i].upper})
    if (std::isfinite(bound)) t = std::max(t, std::abs(bound));
  return t;
}

// 1, 2 or 5 × 10^k: the smallest such step that cuts `length` into at most `count` pieces.
double niceStep(double length, int count) {
  const double raw = length / count;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * decade >= raw) return m * decade;
  return 10 * decade;
}

Color mixColor(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float t) {
  const Eigen::Vector3f c = (1 - t) * a + t * b;
  return {c.x(), c.y(), c.z(), 1.0f};
}

// The smallest camera distance at which every point is in view with `margin` (a fraction of the
// half-width and half-height) to spare. The points' angular offsets shrink as the camera backs
// away along its fixed direction, so the distance is found by bisection.
double fitDistance(OrbitCamera camera, double aspect, const std::vector<Eigen::Vector3d>& points, double margin) {
  const double ty = std::tan(0.5 * camera.fovy * kDegree) * (1 - margin), tx = ty * aspect;
  const auto fits = [&](double distance) {
    camera.distance = distance;
    const Eigen::Matrix4d view = camera.view();
    for (const Eigen::Vector3d& p : points) {
      const Eigen::Vector3d c = (view * p.homogeneous()).head<3>();
      const double depth = -c.z();
      if (!(depth > 1e-9) || std::abs(c.x()) > tx * depth || std::abs(c.y()) > ty * depth) return false;
    }
    return true;
  };
  double low = 0, high = 1;
  for (int k = 0; k < 60 && !fits(high); ++k) low = high, high *= 2;
  for (int k = 0; k < 50; ++k) {
    const double middle = 0.5 * (low + high);
    (fits(middle) ? high : low) = middle;
  }
  return high;
}

}  // namespace

std::shared_ptr<const DrawMesh> drawMesh(const model::TriangleMesh& mesh) {
  const std::size_t nf = mesh.triangles.size();
  std::vector<Eigen::Vector3d> faceNormal(nf);
  std::vector<std::array<double, 3>> cornerAngle(nf);
  std::vector<bool> degenerate(nf, false);
  std::vector<std::vector<std::uint32_t>> facesAt(mesh.vertices.size());
  for (std::size_t f = 0; f < nf; ++f) {
    const auto& t = mesh.triangles[f];
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    const Eigen::Vector3d& b = mesh.vertices[t[1]];
    const Eigen::Vector3d& c = mesh.vertices[t[2]];
    const Eigen::Vector3d n = (b - a).cross(c - a);
    if (!(n.norm() > 0) || t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      degenerate[f] = true;
      continue;
    }
    faceNormal[f] = n.normalized();
    const Eigen::Vector3d p[3] = {a, b, c};
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d u = p[(k + 1) % 3] - p[k], w = p[(k + 2) % 3] - p[k];
      cornerAngle[f][k] = std::atan2(u.cross(w).norm(), u.dot(w));
      facesAt[t[k]].push_back(static_cast<std::uint32_t>(f));
    }
  }
  const double cosCrease = std::cos(model::kCreaseAngle);
  auto out = std::make_shared<DrawMesh>();
  out->positions.reserve(3 * nf);
  out->normals.reserve(3 * nf);
  for (std::size_t f = 0; f < nf; ++f) {
    if (degenerate[f]) continue;
    const auto& t = mesh.triangles[f];
    for (int k = 0; k < 3; ++k) {
      // Angle-weighted mean of the face normals at this vertex within the crease angle.
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (std::uint32_t g : facesAt[t[k]]) {
        if (faceNormal[g].dot(faceNormal[f]) < cosCrease) continue;
        const auto& tg = mesh.triangles[g];
        const int corner = tg[0] == t[k] ? 0 : tg[1] == t[k] ? 1 : 2;
        sum += cornerAngle[g][corner] * faceNormal[g];
      }
      const Eigen::Vector3d n = sum.norm() > 0 ? Eigen::Vector3d(sum.normalized()) : faceNormal[f];
      out->positions.push_back(toFloat(mesh.vertices[t[k]]));
      out->normals.push_back(toFloat(n));
    }
  }
  return out;
}

std::vector<PreparedVisual> prepareVisuals(const model::VisualSet& visuals) {
  std::vector<PreparedVisual> out;
  out.reserve(visuals.visuals.size());
  for (const model::Visual& v : visuals.visuals)
    if (v.rgba[3] > 0)  // alpha 0: not drawn, nor framed
      out.push_back({v.link, v.name, v.origin, v.rgba.cast<float>(), drawMesh(v.mesh)});
  return out;
}

Eigen::Vector3d OrbitCamera::eye() const {
  const double az = azimuth * kDegree, el = elevation * kDegree;
  return target + distance * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
}

Eigen::Matrix4d OrbitCamera::view() const {
  const Eigen::Vector3d e = eye();
  const Eigen::Vector3d forward = (target - e).normalized();
  Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ());
  if (right.norm() < 1e-9) right = forward.cross(Eigen::Vector3d::UnitY());  // looking straight up or down
  right.normalize();
  const Eigen::Vector3d up = right.cross(forward);
  Eigen::Matrix4d v = Eigen::Matrix4d::Identity();
  v.block<1, 3>(0, 0) = right.transpose();
  v.block<1, 3>(1, 0) = up.transpose();
  v.block<1, 3>(2, 0) = -forward.transpose();
  v.block<3, 1>(0, 3) = -v.block<3, 3>(0, 0) * e;
  return v;
}

Eigen::Matrix4d OrbitCamera::projection(double aspect) const {
  const double f = 1.0 / std::tan(0.5 * fovy * kDegree), n = nearPlane, fa = farPlane;
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  p(0, 0) = f / aspect;
  p(1, 1) = f;
  p(2, 2) = (n + fa) / (n - fa);
  p(2, 3) = 2 * n * fa / (n - fa);
  p(3, 2) = -1;
  return p;
}

Eigen::Vector3d Scene::project(const Eigen::Vector3d& p, int width, int height) const {
  const Eigen::Vector4d cameraPoint = camera.view() * p.homogeneous();
  const Eigen::Vector4d clip = camera.projection(static_cast<double>(width) / height) * cameraPoint;
  const Eigen::Vector3d ndc = clip.head<3>() / clip.w();
  return {(ndc.x() + 1) / 2 * width, (1 - ndc.y()) / 2 * height, -cameraPoint.z()};
}

Reach reachOf(const engine::Model& model, const std::vector<PreparedVisual>& visuals) {
  Reach reach;
  const int n = model.nq;
  std::vector<Eigen::Vector3d> anchor(n);
  for (int i = 0; i < n; ++i) anchor[i] = jointAnchor(model, i);
  reach.center = n > 0 ? anchor[0] : Eigen::Vector3d::Zero();
  // chain[i]: the farthest anchor i can be from the centre, by the triangle inequality along
  // the rigid distances between successive anchors (anchor i is fixed in body parent(i) and in body i).
  std::vector<double> chain(n);
  double radius = 0;
  for (int i = 0; i < n; ++i) {
    const int p = model.parent[i];
    chain[i] = (p < 0 ? (anchor[i] - reach.center).norm() : chain[p] + (anchor[i] - anchor[p]).norm()) + travel(model, i);
    radius = std::max(radius, chain[i]);
  }
  std::vector<Eigen::Isometry3d> pose0(model.pose0.begin(), model.pose0.end());
  double lowest = 0;
  for (const PreparedVisual& v : visuals) {
    const engine::Frame* found = engine::findFrame(model, v.link);
    if (found == nullptr) continue;
    const engine::Frame& frame = *found;
    const Eigen::Isometry3d toWorld = linkPose(frame, pose0) * v.origin;
    for (const Eigen::Vector3f& corner : v.mesh->positions) {
      const Eigen::Vector3d x = toWorld * corner.cast<double>();
      lowest = std::min(lowest, x.z());
      radius = std::max(radius, frame.body < 0 ? (x - reach.center).norm() : chain[frame.body] + (x - anchor[frame.body]).norm());
    }
  }
  reach.radius = std::max(radius, 0.05);
  reach.floor = std::min(0.0, lowest);
  return reach;
}

namespace {

// What the default camera frames: the corners of each visual's bounding box at every framed
// pose (the joint origins too, for a robot without visuals).
std::vector<Eigen::Vector3d> framedPoints(const engine::Model& model, const std::vector<PreparedVisual>& visuals,
                                          const std::vector<Eigen::VectorXd>& poses) {
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> boxes;  // per visual: lowest and highest corner, own frame
  for (const PreparedVisual& v : visuals) {
    Eigen::Vector3d low = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), high = -low;
    for (const Eigen::Vector3f& x : v.mesh->positions) low = low.cwiseMin(x.cast<double>()), high = high.cwiseMax(x.cast<double>());
    boxes.emplace_back(low, high);
  }
  engine::Data data(model, 1);
  std::vector<Eigen::Vector3d> points;
  for (const Eigen::VectorXd& q : poses) {
    const std::vector<Eigen::Isometry3d>& bodyPose = engine::forwardKinematics(model, data, engine::toJointValues(model, q));
    for (const Eigen::Isometry3d& pose : bodyPose) points.push_back(pose.translation());
    for (std::size_t k = 0; k < visuals.size(); ++k) {
      const engine::Frame* frame = engine::findFrame(model, visuals[k].link);
      if (frame == nullptr || !(boxes[k].first.array() <= boxes[k].second.array()).all()) continue;
      const Eigen::Isometry3d toWorld = linkPose(*frame, bodyPose) * visuals[k].origin;
      for (int corner = 0; corner < 8; ++corner) {
        const Eigen::Vector3d local((corner & 1 ? boxes[k].second : boxes[k].first).x(),
                                    (corner & 2 ? boxes[k].second : boxes[k].first).y(),
                                    (corner & 4 ? boxes[k].second : boxes[k].first).z());
        points.push_back(toWorld * local);
      }
    }
  }
  return points;
}

}  // namespace

Scene buildScene(const engine::Model& model, const std::vector<PreparedVisual>& visuals, const Eigen::VectorXd& qUser,
                 const SceneOptions& options) {
  if (qUser.size() != model.dof)
    throw std::invalid_argument("q: expected " + std::to_string(model.dof) + " joint values (URDF joint order), got " +
                                std::to_string(qUser.size()));
  if (!qUser.allFinite()) throw std::invalid_argument("q: expected finite joint values");
  engine::Data data(model, 1);
  const std::vector<Eigen::Isometry3d>& bodyPose = engine::forwardKinematics(model, data, engine::toJointValues(model, qUser));

  Scene scene;
  scene.reach = reachOf(model, visuals);
  scene.background = options.background;
  scene.footprint = options.grid;
  const double r = scene.reach.radius;

  for (const PreparedVisual& v : visuals) {
    const engine::Frame* frame = engine::findFrame(model, v.link);
    if (frame == nullptr) continue;
    scene.objects.push_back({v.name, v.link, v.mesh, linkPose(*frame, bodyPose) * v.origin, v.color, false, true});
  }

  // Camera: by default it looks at the middle of the drawn robot's bounding box (over every
  // framed pose) from the nearest distance at which all of it is in view.
  OrbitCamera& camera = scene.camera;
  camera.fovy = options.camera.fovy.value_or(camera.fovy);
  camera.azimuth = options.camera.azimuth.value_or(camera.azimuth);
  camera.elevation = options.camera.elevation.value_or(camera.elevation);
  std::vector<Eigen::Vector3d> framed =
      framedPoints(model, visuals, options.framedPoses.empty() ? std::vector<Eigen::VectorXd>{qUser} : options.framedPoses);
  Eigen::Vector3d low = framed.front(), high = framed.front();
  for (const Eigen::Vector3d& p : framed) low = low.cwiseMin(p), high = high.cwiseMax(p);
  // A robot drawn as (almost) a point, e.g. without visuals: frame a box of a quarter of its reach.
  const double least = 0.25 * scene.reach.radius;
  if ((high - low).norm() < least) {
    const Eigen::Vector3d centre = 0.5 * (low + high), half = Eigen::Vector3d::Constant(0.5 * least);
    low = centre - half, high = centre + half;
    framed.push_back(low), framed.push_back(high);
    for (int corner = 1; corner < 7; ++corner)
      framed.emplace_back(corner & 1 ? high.x() : low.x(), corner & 2 ? high.y() : low.y(), corner & 4 ? high.z() : low.z());
  }
  camera.target = options.camera.target.value_or(0.5 * (low + high));
  camera.distance = options.camera.distance.value_or(fitDistance(camera, options.aspect, framed, 0.06));
  const double reachDistance = (camera.target - scene.reach.center).norm() + r;
  camera.nearPlane = 0.02 * camera.distance;
  camera.farPlane = camera.distance + 4 * reachDistance;

  // Lights, fixed to the camera: the key from the upper left behind the viewer, a weak fill from the right.
  const Eigen::Matrix3d cameraToWorld = camera.view().topLeftCorner<3, 3>().transpose();
  scene.keyLight = (cameraToWorld * Eigen::Vector3d(-0.6, 0.65, 0.45)).normalized();
  scene.fillLight = (cameraToWorld * Eigen::Vector3d(0.8, -0.1, 0.35)).normalized();

  if (options.grid) {
    // Lines every `step` over a square a little wider than the reach, centred under it, on the
    // floor (z = 0, or lower if the robot reaches below it at q = 0); the world x and y axes darker.
    const double step = niceStep(2 * r, 16);
    const double half = std::ceil(1.25 * r / step) * step;
    const double cx = std::round(scene.reach.center.x() / step) * step, cy = std::round(scene.reach.center.y() / step) * step;
    const Color minor = mixColor(options.background, Eigen::Vector3f::Zero(), 0.13f);
    const Color major = mixColor(options.background, Eigen::Vector3f::Zero(), 0.32f);
    const int count = static_cast<int>(std::lround(2 * half / step));
    const double z = scene.reach.floor;
    for (int k = 0; k <= count; ++k) {
      const double x = cx - half + k * step, y = cy - half + k * step;
      scene.lines.push_back({Eigen::Vector3f(x, cy - half, z), Eigen::Vector3f(x, cy + half, z),
                             std::abs(x) < 0.5 * step ? major : minor});
      scene.lines.push_back({Eigen::Vector3f(cx - half, y, z), Eigen::Vector3f(cx + half, y, z),
                             std::abs(y) < 0.5 * step ? major : minor});
    }
  }

  if (options.frameAxes) {
    const double length = options.axesLength > 0 ? options.axesLength : 0.12 * r;
    const auto shaft = drawMesh(model::cylinderMesh(length / 22, length, 16));
    // The cylinder's axis is z, centred: rotate it onto each axis and move it half a length out.
    const Eigen::Isometry3d onAxis[3] = {
        Eigen::Translation3d(length / 2, 0, 0) * Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitY()),
        Eigen::Translation3d(0, length / 2, 0) * Eigen::AngleAxisd(-std::numbers::pi / 2, Eigen::Vector3d::UnitX()),
        Eigen::Isometry3d(Eigen::Translation3d(0, 0, length / 2))};
    const Color colors[3] = {{0.90f, 0.16f, 0.12f, 1.0f}, {0.15f, 0.72f, 0.18f, 1.0f}, {0.16f, 0.36f, 0.95f, 1.0f}};
    const char* names[3] = {"x", "y", "z"};
    for (const engine::Frame& f : model.frames)
      for (int a = 0; a < 3; ++a)
        scene.objects.push_back({"axes:" + f.name + ":" + names[a], f.name, shaft, linkPose(f, bodyPose) * onAxis[a],
                                 colors[a], true, false});
  }

  if (options.sensor) {
    const SensorMarker& s = *options.sensor;
    const engine::Frame* frame = engine::findFrame(model, s.link);
    if (frame == nullptr) throw std::invalid_argument("sensor: no link named \"" + s.link + "\" in the model");
    const double radius = s.radius > 0 ? s.radius : 0.015 * r;
    Eigen::Isometry3d pose = linkPose(*frame, bodyPose);
    pose.translation() = pose * s.point;
    scene.objects.push_back({"sensor", s.link, drawMesh(model::sphereMesh(radius, 12, 24)), pose, s.color, true, false});
  }
  return scene;
}

Scene buildScene(const engine::Model& model, const model::VisualSet& visuals, const Eigen::VectorXd& qUser,
                 const SceneOptions& options) {
  return buildScene(model, prepareVisuals(visuals), qUser, options);
}

}  // namespace appell::render
