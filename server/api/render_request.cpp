#include "api/render_request.hpp"

#include <cmath>
#include <filesystem>

#include "api/energy_request.hpp"
#include "api/json_fields.hpp"
#include "api/model_source.hpp"
#include "api/presets.hpp"
#include "model/urdf_loader.hpp"
#include "model/visuals.hpp"
#include "render/png.hpp"

namespace appell::api {
namespace {

std::string numberText(double x) { return json(x).dump(); }

constexpr double kFarthest = 1e6;  // m: a camera's distance and target, at most

int readSize(const json& request, const std::string& key, int fallback, int maximum) {
  const json* field = member(request, "", key);
  if (field == nullptr) return fallback;
  const std::string ptr = "/" + key;
  const int value = readInteger(*field, ptr);
  if (value < 1 || value > maximum)
    invalidValue(ptr, "expected an image " + key + " of 1.." + std::to_string(maximum) + " pixels, got " + std::to_string(value));
  return static_cast<int>(value);
}

render::CameraOptions readCamera(const json& camera) {
  const std::string ptr = "/camera";
  expectKeys(camera, ptr, {"azimuth", "elevation", "distance", "target", "fov"});
  render::CameraOptions out;
  if (const json* v = member(camera, ptr, "azimuth")) out.azimuth = readNumber(*v, ptr + "/azimuth");
  if (const json* v = member(camera, ptr, "elevation")) {
    const double el = readNumber(*v, ptr + "/elevation");
    if (!(el > -90 && el < 90)) invalidValue(ptr + "/elevation", "expected degrees in (-90, 90), got " + numberText(el));
    out.elevation = el;
  }
  if (const json* v = member(camera, ptr, "distance")) {
    const double d = readNumber(*v, ptr + "/distance");
    if (!(d > 0) || d > kFarthest)
      invalidValue(ptr + "/distance", "expected a distance in (0, " + numberText(kFarthest) + "] m, got " + numberText(d));
    out.distance = d;
  }
  if (const json* v = member(camera, ptr, "target")) {
    out.target = readVector(*v, ptr + "/target", 3, "x, y, z");
    for (int i = 0; i < 3; ++i)
      if (std::abs((*out.target)(i)) > kFarthest)
        invalidValue(ptr + "/target/" + std::to_string(i), "expected at most " + numberText(kFarthest) + " m from the origin, got " +
                                                               numberText((*out.target)(i)));
  }
  if (const json* v = member(camera, ptr, "fov")) {
    const double fov = readNumber(*v, ptr + "/fov");
    if (!(fov >= 1 && fov <= 150)) invalidValue(ptr + "/fov", "expected a vertical field of view of 1..150 degrees, got " + numberText(fov));
    out.fovy = fov;
  }
  return out;
}

render::Scene sceneOf(const RenderRobot& robot, const RenderView& view, const Eigen::VectorXd& q) {
  try {
    return render::buildScene(*robot.model, robot.visuals, q, view.scene);
  } catch (const std::invalid_argument& e) {
    invalidValue("", e.what());  // readRenderView has checked every field: not expected
  }
}

render::Image draw(render::Renderer& renderer, const render::Scene& scene, const RenderView& view) {
  try {
    return renderer.render(scene, view.width, view.height);
  } catch (const std::invalid_argument& e) {
    // Beyond the renderer's own limits: the message names the width or the height.
    invalidValue(std::string(e.what()).find("height") != std::string::npos ? "/height" : "/width", e.what());
  }
}

// A URDF's visuals within the render limits (the bundled models' are trusted): 2,000 sphere
// visuals once took 14 s and 2 GB. Throws ApiError 422 naming `field`.
void checkVisualBudget(const model::VisualSet& visuals, const RenderLimits& limits, const std::string& field) {
  std::size_t triangles = 0;
  for (const model::Visual& v : visuals.visuals) triangles += v.mesh.triangles.size();
  if (visuals.visuals.size() > limits.maxVisuals)
    throw ApiError(422, "too_many_visuals", field,
                   "the robot has " + std::to_string(visuals.visuals.size()) + " visuals; a render draws at most " +
                       std::to_string(limits.maxVisuals));
  if (triangles > limits.maxTriangles)
    throw ApiError(422, "too_many_triangles", field,
                   "the robot's visuals have " + std::to_string(triangles) + " triangles or more; a render draws at most " +
                       std::to_string(limits.maxTriangles) + " (simplify the meshes)");
}

}  // namespace

RenderRobot resolveRenderRobot(const json& request, const model::ModelCatalog& catalog, model::MeshAccess meshAccess,
                               const RenderLimits& limits) {
  RenderRobot robot{resolveModel(request, catalog), {}, {}};
  const json* modelField = member(request, "", "model");
  if (modelField != nullptr) {
    const std::string& id = modelField->get_ref<const std::string&>();  // resolveModel checked it is a string
    if (const model::VisualSet* bundled = catalog.visuals(id)) {
      robot.visualErrors = bundled->errors;
      if (bundled->errors.empty() && !bundled->visuals.empty()) {
        robot.visuals = render::prepareVisuals(*bundled);
        return robot;
      }
      model::VisualSet withBoxes = *bundled;  // a served robot whose meshes are missing (the page draws its own boxes)
      model::addInertiaBoxesWhereMeshesAreMissing(withBoxes, model::readUrdfFile(catalog.find(id)->urdfPath));
      robot.visuals = render::prepareVisuals(withBoxes);
      return robot;
    }
    // A .urdf file (resolveModel accepted it): meshes resolve beside it, then in the models directory.
    const std::string urdfText = model::readUrdfFile(id);
    model::VisualSet visuals = model::loadVisuals(urdfText, std::filesystem::absolute(id).parent_path().string(),
                                                  catalog.meshSearchPath(), model::MeshAccess::kAnyFile, limits.maxTriangles, limits.maxVisuals);
    model::addInertiaBoxesWhereMeshesAreMissing(visuals, urdfText);
    checkVisualBudget(visuals, limits, "/model");
    robot.visuals = render::prepareVisuals(visuals);
    robot.visualErrors = visuals.errors;
    return robot;
  }
  model::VisualSet visuals;
  try {
    const bool served = meshAccess == model::MeshAccess::kInsideSearchPath;
    visuals = model::loadVisuals(request.at("urdf").get<std::string>(), "",
                                 served ? catalog.servedMeshSearchPath() : catalog.meshSearchPath(), meshAccess,
                                 limits.maxTriangles, limits.maxVisuals);
  } catch (const model::MeshAccessError& e) {
    throw ApiError(422, "mesh_not_allowed", "/urdf", e.what());
  }
  model::addInertiaBoxesWhereMeshesAreMissing(visuals, request.at("urdf").get<std::string>());
  checkVisualBudget(visuals, limits, "/urdf");
  robot.visuals = render::prepareVisuals(visuals);
  robot.visualErrors = visuals.errors;
  return robot;
}

RenderView readRenderView(const json& request, const engine::Model& model, const RenderLimits& limits) {
  static const std::vector<std::string_view> keys = [] {
    std::vector<std::string_view> k = energyRequestKeys();
    for (std::string_view view : {"q", "width", "height", "camera", "frames_axes", "background", "grid"}) k.push_back(view);
    return k;
  }();
  expectKeys(request, "", keys);
  RenderView view;
  view.width = readSize(request, "width", view.width, limits.maxWidth);
  view.height = readSize(request, "height", view.height, limits.maxHeight);
  view.scene.aspect = static_cast<double>(view.width) / view.height;
  if (const json* camera = member(request, "", "camera")) view.scene.camera = readCamera(*camera);
  if (const json* axes = member(request, "", "frames_axes")) {
    if (!axes->is_boolean()) wrongType("/frames_axes", "true or false", *axes);
    view.scene.frameAxes = axes->get<bool>();
  }
  if (const json* grid = member(request, "", "grid")) {
    if (!grid->is_boolean()) wrongType("/grid", "true or false", *grid);
    view.scene.grid = grid->get<bool>();
  }
  if (const json* background = member(request, "", "background")) {
    const Eigen::VectorXd rgb = readVector(*background, "/background", 3, "r, g, b");
    for (int c = 0; c < 3; ++c)
      if (!(rgb(c) >= 0 && rgb(c) <= 1))
        invalidValue("/background/" + std::to_string(c), "expected a colour component in [0, 1], got " + numberText(rgb(c)));
    view.scene.background = rgb.cast<float>();
  }
  if (const json* sensor = member(request, "", "sensor")) {
    const std::string ptr = "/sensor";
    expectKeys(*sensor, ptr, {"link", "point", "axis", "gravity", "measured"});  // an energy request's sensor draws too
    render::SensorMarker marker;
    marker.link = readString(required(*sensor, ptr, "link"), ptr + "/link");
    if (engine::findFrame(model, marker.link) == nullptr) invalidValue(ptr + "/link", "no link named \"" + marker.link + "\" in the model");
    if (const json* point = member(*sensor, ptr, "point")) marker.point = readVector(*point, ptr + "/point", 3, "x, y, z");
    view.scene.sensor = marker;
  }
  return view;
}

void refuseKeysOfAMove(const json& request) {
  for (const char* key : {"orders", "trajectory", "tune_duration", "outputs", "precision"})
    if (request.contains(key))
      throw ApiError(400, "unknown_field", std::string("/") + key,
                     std::string("a render of one pose draws \"q\" and reads no \"") + key +
                         "\" (appell render --request FILE --frames N draws a move)");
}

render::Image renderImage(const json& rawRequest, const model::ModelCatalog& catalog, render::Renderer& renderer,
                          const RenderLimits& limits) {
  return renderImage(rawRequest, resolveRenderRobot(expectObject(rawRequest, ""), catalog), renderer, limits);
}

render::Image renderImage(const json& rawRequest, const RenderRobot& robot, render::Renderer& renderer,
                          const RenderLimits& limits) {
  const json& request = expectObject(rawRequest, "");
  const RenderView view = readRenderView(request, *robot.model, limits);
  const Eigen::VectorXd q = readVector(required(request, "", "q"), "/q", robot.model->dof);
  for (Eigen::Index i = 0; i < q.size(); ++i)
    if (std::abs(q(i)) > model::kLargestJointValue)
      invalidValue("/q/" + std::to_string(i), "beyond any pose: at most " + numberText(model::kLargestJointValue) + " rad or m, got " +
                                                  numberText(q(i)));
  return draw(renderer, sceneOf(robot, view, q), view);
}

RenderedPng renderPng(const json& request, const model::ModelCatalog& catalog, const RenderLimits& limits) {
  const RenderRobot robot = resolveRenderRobot(expectObject(request, ""), catalog, model::MeshAccess::kInsideSearchPath, limits);
  return {render::encodePng(renderImage(request, robot, sharedRenderer(), limits), render::PngChannels::kRgba,
                            {limits.maxWidth, limits.maxHeight}),
          robot.visualErrors};
}

void renderTrajectory(const json& rawRequest, int frames, const model::ModelCatalog& catalog, render::Renderer& renderer,
                      const std::function<void(int, double, const Eigen::VectorXd&, const render::Image&)>& onFrame,
                      const RenderLimits& limits) {
  if (frames < 1 || frames > limits.maxFrames)
    invalidValue("/frames", "expected 1.." + std::to_string(limits.maxFrames) + " frames, got " + std::to_string(frames));
  const json request = expandPreset(expectObject(rawRequest, ""));
  renderTrajectory(request, frames, resolveRenderRobot(request, catalog), renderer, onFrame, limits);
}

void renderTrajectory(const json& rawRequest, int frames, const RenderRobot& robot, render::Renderer& renderer,
                      const std::function<void(int, double, const Eigen::VectorXd&, const render::Image&)>& onFrame,
                      const RenderLimits& limits) {
  if (frames < 1 || frames > limits.maxFrames)
    invalidValue("/frames", "expected 1.." + std::to_string(limits.maxFrames) + " frames, got " + std::to_string(frames));
  const json request = expandPreset(expectObject(rawRequest, ""));
  RenderView view = readRenderView(request, *robot.model, limits);
  json design;
  const EnergyRequest move = readEnergyRequest(request, robot.model);
  std::optional<SampledTrajectory> designed;
  const SampledTrajectory& trajectory = trajectoryToEvaluate(move, designed, design);
  const double start = trajectory.motion->startTime(), end = trajectory.motion->endTime();
  std::vector<double> times(frames);
  std::vector<Eigen::VectorXd> poses(frames, Eigen::VectorXd(robot.model->dof));
  for (int k = 0; k < frames; ++k) {
    times[k] = frames == 1 ? start : k == frames - 1 ? end : start + (end - start) * k / (frames - 1);
    trajectory.motion->derivativesInto(times[k], 0, poses[k]);
  }
  // One camera for every frame: the one that frames all the poses, worked out once.
  view.scene.framedPoses = poses;
  const render::OrbitCamera camera = sceneOf(robot, view, poses.front()).camera;
  view.scene.camera = {camera.azimuth, camera.elevation, camera.distance, camera.fovy, camera.target};
  view.scene.framedPoses.clear();
  for (int k = 0; k < frames; ++k) onFrame(k, times[k], poses[k], draw(renderer, sceneOf(robot, view, poses[k]), view));
}

render::Renderer& sharedRenderer() {
  static render::Renderer* const renderer = new render::Renderer();  // never destroyed: no GL teardown at exit
  return *renderer;
}

}  // namespace appell::api
