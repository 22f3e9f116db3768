#include "api/errors.hpp"

namespace appell::api {

nlohmann::json errorBody(const ApiError& error) {
  const nlohmann::json field = error.field.empty() ? nlohmann::json(nullptr) : nlohmann::json(error.field);
  return {{"error", {{"code", error.code}, {"message", error.what()}, {"field", field}}}};
}

std::string errorText(const ApiError& error) {
  return errorBody(error).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace appell::api
