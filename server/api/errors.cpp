#include "api/errors.hpp"

namespace appell::api {

nlohmann::json errorBody(const ApiError& error) {
  const nlohmann::json field = error.field.empty() ? nlohmann::json(nullptr) : nlohmann::json(error.field);
  return {{"error", {{"code", error.code}, {"message", error.what()}, {"field", field}}}};
}

}  // namespace appell::api
