#include "api/json_fields.hpp"

#include <cmath>

namespace appell::api {
namespace {

[[noreturn]] void wrongType(const std::string& pointer, const std::string& expected, const json& got) {
  throw ApiError(400, "invalid_field", pointer, "expected " + expected + ", got " + std::string(got.type_name()));
}

}  // namespace

void invalidValue(const std::string& pointer, const std::string& message) {
  throw ApiError(422, "invalid_value", pointer, message);
}

const json& expectObject(const json& value, const std::string& pointer) {
  if (!value.is_object()) wrongType(pointer.empty() ? "/" : pointer, "an object", value);
  return value;
}

const json* member(const json& parent, const std::string& pointer, const std::string& key) {
  expectObject(parent, pointer);
  const auto it = parent.find(key);
  return it == parent.end() ? nullptr : &*it;
}

const json& required(const json& parent, const std::string& pointer, const std::string& key) {
  const json* value = member(parent, pointer, key);
  if (value == nullptr) throw ApiError(400, "missing_field", pointer + "/" + key, "required field is missing");
  return *value;
}

double readNumber(const json& value, const std::string& pointer) {
  if (!value.is_number()) wrongType(pointer, "a number", value);
  const double x = value.get<double>();
  if (!std::isfinite(x)) invalidValue(pointer, "expected a finite number");
  return x;
}

int readInteger(const json& value, const std::string& pointer) {
  if (!value.is_number_integer()) wrongType(pointer, "an integer", value);
  const auto x = value.get<long long>();
  if (x < -1'000'000'000LL || x > 1'000'000'000LL) invalidValue(pointer, "integer out of range");
  return static_cast<int>(x);
}

const std::string& readString(const json& value, const std::string& pointer) {
  if (!value.is_string()) wrongType(pointer, "a string", value);
  return value.get_ref<const std::string&>();
}

Eigen::VectorXd readVector(const json& value, const std::string& pointer, int size) {
  if (!value.is_array()) wrongType(pointer, "an array of numbers", value);
  if (size >= 0 && static_cast<int>(value.size()) != size)
    invalidValue(pointer, "expected " + std::to_string(size) + " values (one per joint), got " +
                              std::to_string(value.size()));
  Eigen::VectorXd v(value.size());
  for (std::size_t i = 0; i < value.size(); ++i) v(i) = readNumber(value[i], pointer + "/" + std::to_string(i));
  return v;
}

}  // namespace appell::api
