// Pictures of a robot as JSON requests: one pose as a PNG (what POST /api/v1/render answers),
// or a trajectory's poses at evenly spaced times (`appell render --frames`).
//
// Request (every key but the robot and q optional):
//   "model"        bundled model id, or a .urdf path (the CLI; an HTTP handler must refuse
//                  paths, as POST /api/v1/energy does) — exactly one of model, urdf
//   "urdf"         URDF text; its package:// meshes resolve in the models directory (a server
//                  opens no other file: see resolveRenderRobot)
//   "q"            joint values, rad or m, URDF joint order (one pose; not for trajectories)
//   "width", "height"  image size, px, integers 1..4096 (default 800 × 600)
//   "camera"       {"azimuth" deg, "elevation" deg in (−90, 90), "distance" m > 0,
//                   "target" [x, y, z] m, "fov" deg in [1, 150]}: an orbit camera about the
//                   target; each key left out frames the robot in the drawn pose(s) (render::buildScene)
//   "frames_axes"  true: RGB axes at every link frame, drawn on top
//   "background"   [r, g, b] sRGB in [0, 1]
//   "sensor"       {"link", "point" m in the link frame}: a marker (the accelerometer's keys)
//   "grid"         false: no ground grid or footprint
// Errors are ApiError with the field as a JSON pointer: 400 wrong type or missing, 404 unknown
// model or preset, 422 impossible value (wrong q size, size 0 or 100000, unknown link).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/model.hpp"
#include "model/catalog.hpp"
#include "render/image.hpp"
#include "render/offscreen.hpp"
#include "render/scene.hpp"

namespace appell::api {

struct RenderLimits {
  int maxWidth = 4096;   // px
  int maxHeight = 4096;  // px
  int maxFrames = 1000;  // poses of one trajectory
  std::size_t maxVisuals = 1000;          // <visual> elements of a robot that is not bundled (422)
  std::size_t maxTriangles = 2'000'000;   // their triangles, all visuals together (422)
};

// The robot of a request with its visuals prepared for drawing.
struct RenderRobot {
  std::shared_ptr<const engine::Model> model;
  std::vector<render::PreparedVisual> visuals;
  std::vector<std::string> visualErrors;  // meshes that could not be read (the robot is drawn without them)
};
// Inline URDF meshes resolve in the models directory under `meshAccess`: a server passes
// MeshAccess::kInsideSearchPath, and a mesh it may not open is a 422 "mesh_not_allowed"
// naming /urdf, the link and the URI.
// A robot that is not bundled must keep within the limits' visuals and triangles (422).
RenderRobot resolveRenderRobot(const nlohmann::json& request, const model::ModelCatalog& catalog,
                               model::MeshAccess meshAccess = model::MeshAccess::kAnyFile, const RenderLimits& limits = {});

// How to draw: image size and scene options (camera, axes, background, sensor, grid). A render
// request takes the keys of an energy request (a preset's, say: its move) and these.
struct RenderView {
  int width = 800, height = 600;  // px
  render::SceneOptions scene;
};
RenderView readRenderView(const nlohmann::json& request, const engine::Model& model, const RenderLimits& limits = {});

// One pose as PNG bytes (RGBA), with the meshes that could not be read (their links drawn as
// their inertias' boxes): the whole of an HTTP handler's work. Uses sharedRenderer().
// Serves requests: inline URDF meshes only inside the models directory (see resolveRenderRobot).
struct RenderedPng {
  std::string png;
  std::vector<std::string> missingMeshes;  // RenderRobot::visualErrors
};
// A request for a picture of one pose, as sent (before its preset is expanded): a key of an
// energy request's move (orders, trajectory, tune_duration, outputs, precision) is a 400
// unknown_field naming it, not ignored.
void refuseKeysOfAMove(const nlohmann::json& request);

RenderedPng renderPng(const nlohmann::json& request, const model::ModelCatalog& catalog, const RenderLimits& limits = {});
// One pose as an image, drawn by `renderer`.
render::Image renderImage(const nlohmann::json& request, const model::ModelCatalog& catalog, render::Renderer& renderer,
                          const RenderLimits& limits = {});
// The same for a robot already resolved (a handler that keeps robots, the CLI).
render::Image renderImage(const nlohmann::json& request, const RenderRobot& robot, render::Renderer& renderer,
                          const RenderLimits& limits = {});

// A trajectory request ("preset" expanded, "tune_duration" applied as for energy) drawn at
// `frames` evenly spaced times over the whole trajectory (its start and end included; one frame:
// the start). `onFrame(index, time s, q (user order), image)` receives each frame as it is
// drawn, so a long sequence is never held in memory. Throws ApiError (field "/frames" for a
// count outside 1..maxFrames).
void renderTrajectory(const nlohmann::json& request, int frames, const model::ModelCatalog& catalog,
                      render::Renderer& renderer,
                      const std::function<void(int, double, const Eigen::VectorXd&, const render::Image&)>& onFrame,
                      const RenderLimits& limits = {});
// The same for a robot already resolved from the (preset-expanded) request.
void renderTrajectory(const nlohmann::json& request, int frames, const RenderRobot& robot, render::Renderer& renderer,
                      const std::function<void(int, double, const Eigen::VectorXd&, const render::Image&)>& onFrame,
                      const RenderLimits& limits = {});

// The renderer renderPng draws with: one for the process, created on first use (its frames are
// drawn one at a time; see render/offscreen.hpp), never destroyed.
render::Renderer& sharedRenderer();

}  // namespace appell::api
