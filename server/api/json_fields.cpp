#include "api/json_fields.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace appell::api {

[[noreturn]] void wrongType(const std::string& pointer, const std::string& expected, const json& got) {
  const std::string given = got.is_number() || got.is_boolean() ? got.dump() : std::string(got.type_name());
  throw ApiError(400, "invalid_field", pointer, "expected " + expected + ", got " + given);
}

namespace {

// Levenshtein distance: insertions, deletions and substitutions of one character.
std::size_t editDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string pointerToken(const std::string& key) {
  std::string escaped;
  for (char c : key) escaped += c == '~' ? "~0" : c == '/' ? "~1" : std::string(1, c);
  return escaped;
}

const json& expectKeys(const json& value, const std::string& pointer, const std::vector<std::string_view>& known) {
  expectObject(value, pointer);
  for (const auto& [key, item] : value.items()) {
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::string_view nearest;
    std::size_t best = std::max<std::size_t>(2, key.size() / 3) + 1;  // a suggestion within a third of the key
    for (std::string_view k : known)
      if (const std::size_t d = editDistance(key, k); d < best) best = d, nearest = k;
    std::string list;
    for (std::string_view k : known) list += (list.empty() ? "" : ", ") + std::string(k);
    throw ApiError(400, "unknown_field", pointer + "/" + pointerToken(key),
                   "unknown key \"" + key + "\"" +
                       (nearest.empty() ? "" : "; did you mean \"" + std::string(nearest) + "\"?") + " (expected: " + list + ")");
  }
  return value;
}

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
  constexpr long long kLargest = 1'000'000'000;
  // 5.0 is an integer too, as JSON Schema counts them (draft 6 on): clients that hold every
  // number as a double send integers so.
  const bool whole = value.is_number_float() && std::isfinite(value.get<double>()) &&
                     value.get<double>() == std::floor(value.get<double>());
  if (!value.is_number_integer() && !whole) wrongType(pointer, "an integer", value);
  if ((whole && std::abs(value.get<double>()) > kLargest) ||
      (value.is_number_unsigned() && value.get<std::uint64_t>() > static_cast<std::uint64_t>(kLargest)))
    invalidValue(pointer, "integer out of range");
  const long long x = whole ? static_cast<long long>(value.get<double>()) : value.get<long long>();
  if (x < -kLargest || x > kLargest) invalidValue(pointer, "integer out of range");
  return static_cast<int>(x);
}

const std::string& readString(const json& value, const std::string& pointer) {
  if (!value.is_string()) wrongType(pointer, "a string", value);
  return value.get_ref<const std::string&>();
}

Eigen::VectorXd readVector(const json& value, const std::string& pointer, int size, const char* each) {
  if (!value.is_array()) wrongType(pointer, "an array of numbers", value);
  if (size >= 0 && static_cast<int>(value.size()) != size)
    invalidValue(pointer, "expected " + std::to_string(size) + " values (" + each + "), got " + std::to_string(value.size()));
  Eigen::VectorXd v(value.size());
  for (std::size_t i = 0; i < value.size(); ++i) v(i) = readNumber(value[i], pointer + "/" + std::to_string(i));
  return v;
}

}  // namespace appell::api
