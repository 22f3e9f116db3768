#include "api/model_source.hpp"

#include <filesystem>

#include "api/json_fields.hpp"
#include "api/urdf_cache.hpp"

namespace appell::api {

model::LoadOptions readLoadOptions(const json& request) {
  model::LoadOptions options;
  if (const json* chain = member(request, "", "chain")) {
    expectKeys(*chain, "/chain", {"root", "tip"});
    options.chain = model::SubChain{readString(required(*chain, "/chain", "root"), "/chain/root"),
                                    readString(required(*chain, "/chain", "tip"), "/chain/tip")};
  }
  if (const json* locked = member(request, "", "locked")) {
    for (const auto& [joint, value] : expectObject(*locked, "/locked").items())
      options.locked[joint] = readNumber(value, "/locked/" + pointerToken(joint));
  }
  if (const json* strict = member(request, "", "strict_inertia")) {
    if (!strict->is_boolean()) throw ApiError(400, "invalid_field", "/strict_inertia", "expected true or false");
    options.strictInertia = strict->get<bool>();
  }
  return options;
}

std::shared_ptr<const engine::Model> parseUrdf(const std::string& urdfText, const model::LoadOptions& options,
                                               UrdfCache* urdfCache, const std::string& field) {
  if (urdfCache != nullptr) return urdfCache->model(urdfText, options, field);
  try {
    return std::make_shared<const engine::Model>(model::loadUrdf(urdfText, options));
  } catch (const model::ModelError& e) {
    throw urdfError(e, field);
  }
}

ApiError urdfError(const model::ModelError& error, const std::string& field) {
  std::string pointer;
  for (const std::string& token : error.option()) pointer.append("/").append(pointerToken(token));
  return ApiError(422, "invalid_urdf", pointer.empty() ? field : pointer, error.what());
}

namespace {

bool isDefault(const model::LoadOptions& options) {
  return !options.chain && options.locked.empty() && !options.strictInertia;
}

std::shared_ptr<const engine::Model> robotOf(const json& request, const model::ModelCatalog& catalog, UrdfCache* urdfCache) {
  const json* modelField = member(request, "", "model");
  const json* urdfField = member(request, "", "urdf");
  if ((modelField == nullptr) == (urdfField == nullptr))
    throw ApiError(400, "missing_field", "/model",
                   "give exactly one of \"model\" (a bundled model id or a .urdf path) and \"urdf\" (URDF text)");
  const model::LoadOptions options = readLoadOptions(request);
  if (urdfField != nullptr) return parseUrdf(readString(*urdfField, "/urdf"), options, urdfCache, "/urdf");
  const std::string& id = readString(*modelField, "/model");
  if (const model::CatalogEntry* entry = catalog.find(id)) {
    if (isDefault(options)) return catalog.model(id);
    try {
      return parseUrdf(model::readUrdfFile(entry->urdfPath), options, urdfCache, "/model");
    } catch (const model::ModelError& e) {
      throw urdfError(e, "/model");
    }
  }
  std::error_code ec;
  if (model::isUrdfFileName(id) && std::filesystem::is_regular_file(id, ec)) {
    try {
      return std::make_shared<const engine::Model>(model::loadUrdfFile(id, options));
    } catch (const model::ModelError& e) {
      throw urdfError(e, "/model");
    }
  }
  std::string known;
  for (const auto& entry : catalog.entries()) known += (known.empty() ? "" : ", ") + entry.id;
  const bool relativePath = model::isUrdfFileName(id) && std::filesystem::path(id).is_relative();
  throw ApiError(404, "unknown_model", "/model",
                 "no bundled model or .urdf file named \"" + id + "\" (bundled: " + known + ")" +
                     (relativePath ? "; looked for the file in " + std::filesystem::current_path(ec).string() : ""));
}

// `payload`: {"link", "mass" (kg), "com" (m, link frame), "inertia" ([ixx, iyy, izz, ixy, ixz, iyz],
// kg·m² about the payload's centre of mass, link axes)}; the default link is the last one of the chain.
// A payload's inertia that no rigid body has is computed as given, with a warning, as a link's
// is, and refused with strict_inertia (a point mass, zero inertia, is a payload).
void attachPayload(engine::Model& model, const json& payload, bool strictInertia) {
  const std::string ptr = "/payload";
  expectKeys(payload, ptr, {"link", "mass", "com", "inertia"});
  const engine::Frame* frame = nullptr;
  if (const json* link = member(payload, ptr, "link")) {
    const std::string& name = readString(*link, ptr + "/link");
    frame = engine::findFrame(model, name);
    if (frame == nullptr) invalidValue(ptr + "/link", "no link named \"" + name + "\" in the model");
    if (frame->body < 0) invalidValue(ptr + "/link", "link \"" + name + "\" is fixed to the base and does not move");
  }
  const int body = frame != nullptr ? frame->body : model.nq - 1;
  const Eigen::Isometry3d placement = frame != nullptr ? frame->placement : Eigen::Isometry3d::Identity();

  engine::MassProperties local;
  local.mass = readNumber(required(payload, ptr, "mass"), ptr + "/mass");
  if (local.mass <= 0) invalidValue(ptr + "/mass", "expected a mass > 0 (kg)");
  if (const json* com = member(payload, ptr, "com")) local.com = readVector(*com, ptr + "/com", 3, "x, y, z");
  if (const json* inertia = member(payload, ptr, "inertia")) {
    const Eigen::VectorXd i = readVector(*inertia, ptr + "/inertia", 6, "ixx, iyy, izz, ixy, ixz, iyz");
    local.inertia << i(0), i(3), i(4), i(3), i(1), i(5), i(4), i(5), i(2);
  }
  const std::string linkName = frame != nullptr ? frame->name : model.bodyNames[body];
  // a point mass (no inertia, or zeros) is a payload as users give one: not warned of
  if (const std::string problem = local.inertia.isZero(0.0) ? "" : engine::inertiaNotPhysical(local.inertia, local.mass);
      !problem.empty()) {
    if (strictInertia) invalidValue(ptr + "/inertia", problem + " (strict_inertia)");
    model.warnings.push_back({"inertia_not_physical", linkName, "the payload on link '" + linkName + "': " + problem +
                              "; computed as given", engine::principalMoments(local.inertia)});
  }
  engine::MassProperties inBody = local;
  inBody.com = placement * local.com;
  inBody.inertia = placement.linear() * local.inertia * placement.linear().transpose();
  try {
    engine::attachPayload(model, body, inBody);
  } catch (const std::invalid_argument& e) {
    invalidValue(ptr + "/inertia", e.what());
  }
}

}  // namespace

void resolveModelBeside(json& request, const std::string& requestFile) {
  const auto model = request.find("model");
  if (!request.is_object() || model == request.end() || !model->is_string()) return;
  const std::filesystem::path path = model->get<std::string>();
  std::error_code ec;
  if (!model::isUrdfFileName(path.string()) || path.is_absolute() || std::filesystem::exists(path, ec)) return;
  const std::filesystem::path beside = std::filesystem::path(requestFile).parent_path() / path;
  if (std::filesystem::is_regular_file(beside, ec)) {
    *model = beside.lexically_normal().string();
    return;
  }
  throw ApiError(404, "unknown_model", "/model",
                 "no .urdf file \"" + path.string() + "\" in the current directory (" + std::filesystem::current_path(ec).string() +
                     ") or beside the request (" + std::filesystem::absolute(beside, ec).parent_path().lexically_normal().string() + ")");
}

std::shared_ptr<const engine::Model> resolveModel(const json& request, const model::ModelCatalog& catalog,
                                                  UrdfCache* urdfCache) {
  std::shared_ptr<const engine::Model> shared = robotOf(request, catalog, urdfCache);
  const json* gravity = member(request, "", "gravity");
  const json* payload = member(request, "", "payload");
  if (gravity == nullptr && payload == nullptr) return shared;
  auto model = std::make_shared<engine::Model>(*shared);
  if (gravity != nullptr) model->gravity = readVector(*gravity, "/gravity", 3, "x, y, z");
  if (payload != nullptr) attachPayload(*model, *payload, readLoadOptions(request).strictInertia);
  return model;
}

}  // namespace appell::api
