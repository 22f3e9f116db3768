// Reading request fields with errors that name them (JSON pointers).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "api/errors.hpp"

namespace appell::api {

using nlohmann::json;

// `key` as one JSON-pointer token (RFC 6901: '~' as ~0, '/' as ~1).
std::string pointerToken(const std::string& key);

// The member `key` of object `parent` (at `pointer`), or nullptr when absent.
const json* member(const json& parent, const std::string& pointer, const std::string& key);
// The same, but a missing member is an error.
const json& required(const json& parent, const std::string& pointer, const std::string& key);

const json& expectObject(const json& value, const std::string& pointer);
// An object whose keys are all in `known`: any other key is a 400 "unknown_field" naming it,
// with the nearest known key as a suggestion when one is close (a typo must not fall back to
// a default). Returns the object.
const json& expectKeys(const json& value, const std::string& pointer, const std::vector<std::string_view>& known);
double readNumber(const json& value, const std::string& pointer);  // finite
int readInteger(const json& value, const std::string& pointer);
const std::string& readString(const json& value, const std::string& pointer);
// An array of `size` finite numbers (size < 0: any length).
// `each` says what the values are, in the message when there are not `size` of them.
Eigen::VectorXd readVector(const json& value, const std::string& pointer, int size = -1, const char* each = "one per joint");

// 422 invalid_value: a well-formed value that is impossible.
[[noreturn]] void invalidValue(const std::string& pointer, const std::string& message);

// A 400 invalid_field at `pointer`: "expected <expected>, got 2.5" (a number or a boolean as
// given, any other value by its type: "got string").
[[noreturn]] void wrongType(const std::string& pointer, const std::string& expected, const nlohmann::json& got);

}  // namespace appell::api
