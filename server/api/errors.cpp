#include "api/errors.hpp"

namespace appell::api {

nlohmann::json errorBody(const ApiError& error) {
  const nlohmann::json field = error.field.empty() ? nlohmann::json(nullptr) : nlohmann::json(error.field);
  nlohmann::json body = {{"code", error.code}, {"message", error.what()}, {"field", field}};
  if (error.details.is_object()) body.update(error.details);
  return {{"error", std::move(body)}};
}

std::string jsonText(const nlohmann::json& value) {
  return value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string errorText(const ApiError& error) { return jsonText(errorBody(error)); }

}  // namespace appell::api
