// The abstract scene of a robot pose (no GL): what to draw, where, in which colour, seen from
// where — like MuJoCo's mjv_updateScene. offscreen.hpp draws it (mjr_render).
//
// World frame = the model's base frame (URDF root), z up, m. Colours are sRGB in [0, 1].
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/model.hpp"
#include "model/mesh.hpp"
#include "model/visuals.hpp"

namespace appell::render {

using Color = Eigen::Vector4f;  // sRGB r, g, b, a in [0, 1]

// Triangles ready to draw: three corners per triangle, each with a "creased" normal (the
// angle-weighted mean of the neighbouring face normals within model::kCreaseAngle, like
// model::exportGlb), so curved tessellations shade smoothly and box edges stay sharp.
struct DrawMesh {
  std::vector<Eigen::Vector3f> positions;  // m, the mesh's own frame, 3 per triangle
  std::vector<Eigen::Vector3f> normals;    // unit, same frame, one per position
};

// Builds the DrawMesh of an indexed mesh (degenerate triangles dropped).
std::shared_ptr<const DrawMesh> drawMesh(const model::TriangleMesh& mesh);

// One URDF visual converted once for drawing; reuse across frames (a trajectory, a server).
struct PreparedVisual {
  std::string link;                       // URDF link
  std::string name;                       // model::Visual::name
  Eigen::Isometry3d origin;               // visual frame in the link frame
  Color color;                            // from the URDF material
  std::shared_ptr<const DrawMesh> mesh;   // visual frame
};
std::vector<PreparedVisual> prepareVisuals(const model::VisualSet& visuals);

// Something to draw: a mesh at a pose, in one colour.
struct SceneObject {
  std::string name;                        // visual name; "axes:<link>:x|y|z"; "sensor"
  std::string link;                        // the URDF link it is attached to ("" for none)
  std::shared_ptr<const DrawMesh> mesh;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // mesh frame -> world
  Color color{0.7f, 0.7f, 0.7f, 1.0f};
  bool overlay = false;  // drawn after everything else over a cleared depth buffer: never hidden by the robot
  bool shadow = true;    // casts a footprint on the floor (Reach::floor)
};

// A line segment drawn unlit, 1 pixel wide (the ground grid).
struct SceneLine {
  Eigen::Vector3f from, to;  // world, m
  Color color;
};

// An orbit camera around `target`: the eye sits at distance `distance` in the direction
// (cos el cos az, cos el sin az, sin el) from the target; world z is up in the image.
struct OrbitCamera {
  double azimuth = -60;                          // deg, about world z from +x toward +y
  double elevation = 20;                         // deg above the xy plane (|el| < 90)
  double distance = 2;                           // m, eye to target (> 0)
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  // m, world
  double fovy = 25;                              // deg, vertical field of view
  double nearPlane = 0.05;                       // m
  double farPlane = 20;                          // m

  Eigen::Vector3d eye() const;                   // m, world
  Eigen::Matrix4d view() const;                  // world -> camera (right-handed, looking along −z)
  Eigen::Matrix4d projection(double aspect) const;  // camera -> clip (OpenGL conventions), aspect = width / height
};

// Camera settings to override; each one left empty takes the default that frames the drawn robot.
struct CameraOptions {
  std::optional<double> azimuth, elevation, distance, fovy;  // deg, deg, m, deg
  std::optional<Eigen::Vector3d> target;                     // m, world
};

// A marker at a point of a link (an accelerometer, a tool centre point).
struct SensorMarker {
  std::string link;                                    // URDF link
  Eigen::Vector3d point = Eigen::Vector3d::Zero();     // m, link frame
  double radius = 0;                                   // m; 0: 1.5 % of the reach radius
  Color color{1.0f, 0.75f, 0.0f, 1.0f};
};

struct SceneOptions {
  CameraOptions camera;
  double aspect = 4.0 / 3.0;       // width / height of the image the default camera frames
  bool frameAxes = false;          // RGB axes (x red, y green, z blue) at every link frame, drawn on top
  double axesLength = 0;           // m; 0: 12 % of the reach radius
  std::optional<SensorMarker> sensor;
  bool grid = true;                // ground grid on the floor (Reach::floor) and the robot's footprint on it
  // Joint values (URDF order) of the poses the default camera frames, so that every frame of
  // a move is seen from one place; empty: the pose drawn.
  std::vector<Eigen::VectorXd> framedPoses;
  Eigen::Vector3f background{0.80f, 0.83f, 0.87f};  // sRGB
};

// A sphere that contains the robot in every pose: centred on the first joint's axis, radius
// = the longest chain of rigid distances between successive joint axes plus the farthest
// visual vertex from its body's joint (prismatic joints add their largest finite travel).
// It sizes the floor grid, the frame axes and the clipping planes.
struct Reach {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // m, world
  double radius = 0.5;                               // m
  double floor = 0;  // m, world z: the lowest point of the visuals at q = 0, or 0 if that is higher
};
Reach reachOf(const engine::Model& model, const std::vector<PreparedVisual>& visuals);

struct Scene {
  std::vector<SceneObject> objects;
  std::vector<SceneLine> lines;
  OrbitCamera camera;
  Eigen::Vector3f background{0.80f, 0.83f, 0.87f};  // sRGB
  Eigen::Vector3d keyLight = Eigen::Vector3d::UnitZ();   // world, unit, from the scene toward the light
  Eigen::Vector3d fillLight = Eigen::Vector3d::UnitX();  // world, unit, a weaker light from the other side
  bool footprint = true;                             // draw the objects' shadows on the floor (reach.floor)
  Reach reach;

  // Where world point p lands in an image of width × height: x right, y down, pixels
  // (pixel centres at +0.5). z: the camera-space depth (m, > 0 in front of the camera).
  Eigen::Vector3d project(const Eigen::Vector3d& p, int width, int height) const;
};

// The scene of the robot at joint values qUser (the user's joint order: URDF text order).
// Each visual is placed at bodyPose(its link's body) × link placement × visual origin (a link
// fixed to the base: placement × origin). Throws std::invalid_argument when qUser does not
// have model.dof values, or the sensor's link is not a link of the model. Visuals of links the
// model does not know are skipped.
Scene buildScene(const engine::Model& model, const std::vector<PreparedVisual>& visuals, const Eigen::VectorXd& qUser,
                 const SceneOptions& options = {});
// The same, preparing the visuals on the way (for one frame; prepare once for many).
Scene buildScene(const engine::Model& model, const model::VisualSet& visuals, const Eigen::VectorXd& qUser,
                 const SceneOptions& options = {});

}  // namespace appell::render
