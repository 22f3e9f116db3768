// JSON numbers written straight into text, for responses too long to go through a
// nlohmann::json tree.
#pragma once

#include <Eigen/Core>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <span>
#include <string>
#include <system_error>

namespace appell::api {

inline constexpr int kShortestDigits = 0;  // significant digits: the shortest text that reads back exactly
inline constexpr std::size_t kMaxJsonNumberChars = 32;  // what writeJsonNumber may write, at most

// The digits to write `value` with: `significantDigits`, unless rounding to them reaches
// beyond the largest double (1.7976931348623157e308 to 1 digit is 2e308, which reads as
// infinity): then the shortest text. Only |value| ≥ 1e308 can round so.
inline int digitsWithinRange(double value, int significantDigits) {
  if (significantDigits == kShortestDigits || !(std::abs(value) >= 1e308)) return significantDigits;
  char buffer[kMaxJsonNumberChars];
  const auto written = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, significantDigits);
  double rounded = 0;
  return std::from_chars(buffer, written.ptr, rounded).ec == std::errc() ? significantDigits : kShortestDigits;
}

// Writes `value` as a JSON number at `at` and returns the end: with kShortestDigits the
// shortest text that reads back to the same double, else rounded to `significantDigits`
// (1..17; digitsWithinRange). Like nlohmann::json's dump, the text always reads as a
// floating-point number ("2.0", not "2") and a non-finite value is null.
inline char* writeJsonNumber(char* at, double value, int significantDigits = kShortestDigits) {
  significantDigits = digitsWithinRange(value, significantDigits);
  if (!std::isfinite(value)) {
    for (char c : {'n', 'u', 'l', 'l'}) *at++ = c;
    return at;
  }
  if (value == 0) {  // common in series (joints that do not move), and cheap to spell
    if (std::signbit(value)) *at++ = '-';
    for (char c : {'0', '.', '0'}) *at++ = c;
    return at;
  }
  char* const end = significantDigits == kShortestDigits
                        ? std::to_chars(at, at + kMaxJsonNumberChars, value).ptr
                        : std::to_chars(at, at + kMaxJsonNumberChars, value, std::chars_format::general, significantDigits).ptr;
  for (const char* c = at; c != end; ++c)
    if (*c == '.' || *c == 'e') return end;
  end[0] = '.';
  end[1] = '0';
  return end + 2;
}

inline void appendJsonNumber(std::string& out, double value, int significantDigits = kShortestDigits) {
  char buffer[kMaxJsonNumberChars + 2];
  out.append(buffer, writeJsonNumber(buffer, value, significantDigits));
}

// The double that writeJsonNumber's text for `value` reads back as.
inline double roundedJsonNumber(double value, int significantDigits) {
  significantDigits = digitsWithinRange(value, significantDigits);
  if (significantDigits == kShortestDigits || !std::isfinite(value)) return value;
  char buffer[kMaxJsonNumberChars];
  const auto written = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, significantDigits);
  double rounded = value;
  std::from_chars(buffer, written.ptr, rounded);
  return rounded;
}

// Room `out` needs for `numbers` numbers in `arrays` arrays (brackets and commas included).
inline std::size_t jsonArrayBound(std::size_t numbers, std::size_t arrays) {
  return numbers * (kMaxJsonNumberChars + 1) + arrays * 3;
}

// [v0,v1,…]
inline void appendJsonArray(std::string& out, std::span<const double> values, int significantDigits = kShortestDigits) {
  const std::size_t start = out.size();
  out.resize(start + jsonArrayBound(values.size(), 1));
  char* at = out.data() + start;
  *at++ = '[';
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) *at++ = ',';
    at = writeJsonNumber(at, values[i], significantDigits);
  }
  *at++ = ']';
  out.resize(static_cast<std::size_t>(at - out.data()));
}

// [[row 0],[row 1],…]: one array per row of `rows`.
inline void appendJsonRows(std::string& out, const Eigen::MatrixXd& rows, int significantDigits = kShortestDigits) {
  const auto count = static_cast<std::size_t>(rows.rows()), width = static_cast<std::size_t>(rows.cols());
  const std::size_t start = out.size();
  out.resize(start + jsonArrayBound(count * width, count + 1));
  char* at = out.data() + start;
  *at++ = '[';
  for (Eigen::Index r = 0; r < rows.rows(); ++r) {
    if (r > 0) *at++ = ',';
    *at++ = '[';
    for (Eigen::Index c = 0; c < rows.cols(); ++c) {
      if (c > 0) *at++ = ',';
      at = writeJsonNumber(at, rows(r, c), significantDigits);
    }
    *at++ = ']';
  }
  *at++ = ']';
  out.resize(static_cast<std::size_t>(at - out.data()));
}

}  // namespace appell::api
