// Errors that reach a user: a status (HTTP; the CLI exits 2), a stable code, the field at
// fault as a JSON pointer, and a message that says what was expected.
#pragma once

#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace appell::api {

class ApiError : public std::runtime_error {
 public:
  ApiError(int status, std::string code, std::string field, const std::string& message)
      : std::runtime_error(field.empty() ? message : field + ": " + message),
        status(status), code(std::move(code)), field(std::move(field)) {}
  int status;        // 400 malformed, 404 unknown, 413 too large, 422 impossible values
  std::string code;  // e.g. "invalid_json", "invalid_field", "unknown_model", "invalid_urdf"
  std::string field; // JSON pointer, "" when the request as a whole is at fault
  nlohmann::json details;  // what the error body carries besides (null: nothing)
};

// {"error": {"code", "message", "field"}}; field is null when the request as a whole is at fault.
// Details, when there are any, are members of "error" too.
nlohmann::json errorBody(const ApiError& error);

// A document as compact text; bytes that are not UTF-8 (names and messages may quote the
// request) become U+FFFD, where dump() would throw.
std::string jsonText(const nlohmann::json& value);

// errorBody as jsonText.
std::string errorText(const ApiError& error);

}  // namespace appell::api
