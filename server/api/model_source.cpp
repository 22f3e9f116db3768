#include "api/model_source.hpp"

#include <filesystem>

#include "api/json_fields.hpp"
#include "model/urdf_loader.hpp"

namespace appell::api {

engine::Model resolveModel(const json& request) {
  const json* modelField = member(request, "", "model");
  const json* urdfField = member(request, "", "urdf");
  if ((modelField == nullptr) == (urdfField == nullptr))
    throw ApiError(400, "missing_field", "/model", "give exactly one of \"model\" (a model id or .urdf path) and \"urdf\" (URDF text)");

  engine::Vector3 gravity(0, 0, -9.81);
  if (const json* g = member(request, "", "gravity")) gravity = readVector(*g, "/gravity", 3);

  if (urdfField != nullptr) {
    const std::string& text = readString(*urdfField, "/urdf");
    try {
      return model::loadUrdf(text, gravity);
    } catch (const model::ModelError& e) {
      throw ApiError(422, "invalid_urdf", "/urdf", e.what());
    }
  }
  const std::string& path = readString(*modelField, "/model");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw ApiError(404, "unknown_model", "/model", "no model named \"" + path + "\"");
  try {
    return model::loadUrdfFile(path, gravity);
  } catch (const model::ModelError& e) {
    throw ApiError(422, "invalid_urdf", "/model", e.what());
  }
}

}  // namespace appell::api
