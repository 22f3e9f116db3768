#include "api/json_body.hpp"

#include <algorithm>
#include <cctype>
#include <string>
#include <vector>

#include "api/errors.hpp"
#include "api/json_fields.hpp"

namespace appell::api {

std::size_t invalidUtf8Offset(std::string_view text) {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  std::size_t i = 0;
  while (i < n) {
    const unsigned char c = s[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    // Unicode 15, table 3-7: the well-formed byte sequences.
    int length = 0;
    unsigned char lo = 0x80, hi = 0xBF;  // range of the second byte
    if (c >= 0xC2 && c <= 0xDF) length = 2;
    else if (c == 0xE0) length = 3, lo = 0xA0;
    else if ((c >= 0xE1 && c <= 0xEC) || c == 0xEE || c == 0xEF) length = 3;
    else if (c == 0xED) length = 3, hi = 0x9F;  // no surrogates
    else if (c == 0xF0) length = 4, lo = 0x90;
    else if (c >= 0xF1 && c <= 0xF3) length = 4;
    else if (c == 0xF4) length = 4, hi = 0x8F;  // <= U+10FFFF
    else return i;
    if (i + length > n) return i;
    if (s[i + 1] < lo || s[i + 1] > hi) return i;
    for (int k = 2; k < length; ++k)
      if (s[i + k] < 0x80 || s[i + k] > 0xBF) return i;
    i += length;
  }
  return std::string_view::npos;
}

int jsonNestingDepth(std::string_view text, int limit) {
  int depth = 0, deepest = 0;
  bool inString = false, escaped = false;
  for (const char c : text) {
    if (inString) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') inString = false;
      continue;
    }
    if (c == '"') {
      inString = true;
    } else if (c == '[' || c == '{') {
      if (++depth > deepest && (deepest = depth) > limit) return deepest;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

namespace {

// Where JSON text stops being JSON: a SAX pass that keeps the path to the value being read, so
// that a syntax error can name its field (a NaN in a 2 MB request is found by its pointer).
class ErrorPointer : public nlohmann::json_sax<nlohmann::json> {
 public:
  std::string pointer;     // at the error: the field being read ("" for the document)
  bool valueDue = false;   // at the error: a value was due (not a key)

  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override { return open(false); }
  bool key(string_t& k) override {
    path_.back().key = k;
    path_.back().keyRead = true;
    return true;
  }
  bool end_object() override { return close(); }
  bool start_array(std::size_t) override { return open(true); }
  bool end_array() override { return close(); }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override {
    // each level's element; at the innermost level the array itself (the error may be in its
    // element or just after it), and the object itself between its members (in a key)
    for (std::size_t i = 0; i < path_.size(); ++i) {
      const Level& level = path_[i];
      if (i + 1 == path_.size() && (level.array || !level.keyRead)) break;
      pointer.append("/").append(level.array ? std::to_string(std::max(level.index, 0)) : pointerToken(level.key));
    }
    valueDue = path_.empty() || path_.back().array || path_.back().keyRead;
    return false;
  }

 private:
  struct Level {
    bool array;
    int index;  // the array's element being read (-1 before the first)
    std::string key;
    bool keyRead = false;  // an object's: its key is read, its value not yet
  };
  std::vector<Level> path_;
  bool value() {
    if (!path_.empty() && path_.back().array) ++path_.back().index;
    if (!path_.empty() && !path_.back().array) path_.back().keyRead = false;
    return true;
  }
  bool open(bool array) {
    if (!path_.empty() && path_.back().array) ++path_.back().index;  // the value is this container:
    path_.push_back({array, -1, {}, false});                        // its member stays in the path
    return true;
  }
  bool close() {
    path_.pop_back();
    if (!path_.empty() && !path_.back().array) path_.back().keyRead = false;
    return true;
  }
};

}  // namespace

nlohmann::json parseJsonBody(std::string_view text, int maxDepth) {
  if (const std::size_t at = invalidUtf8Offset(text); at != std::string_view::npos)
    throw api::ApiError(400, "invalid_utf8", "", "the request body is not valid UTF-8 (byte " + std::to_string(at) + ")");
  if (jsonNestingDepth(text, maxDepth) > maxDepth)
    throw api::ApiError(400, "too_deep", "",
                        "the request nests arrays and objects more than " + std::to_string(maxDepth) + " levels deep");
  if (text.find_first_not_of(" \t\r\n") == std::string_view::npos)
    throw api::ApiError(400, "invalid_json", "", "the request is empty: send it as a JSON object");
  try {
    return nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for numbers beyond a double
    ErrorPointer where;
    nlohmann::json::sax_parse(text.begin(), text.end(), &where);
    std::string message = std::string("the request is not valid JSON: ") + e.what();
    if (const auto* parse = dynamic_cast<const nlohmann::json::parse_error*>(&e); parse != nullptr && parse->byte > 0) {
      // NaN and Infinity, which rosbridge and Python's json.dumps write for a missing value, are not JSON
      // the whole word at the error, read where a value was due
      std::size_t start = std::min(parse->byte - 1, text.size()), end = start;
      while (start > 0 && (std::isalpha(static_cast<unsigned char>(text[start - 1])) || text[start - 1] == '-')) --start;
      while (end < text.size() && std::isalpha(static_cast<unsigned char>(text[end]))) ++end;
      std::string word(text.substr(start, end - start));
      for (char& c : word) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (word.starts_with("-")) word.erase(0, 1);
      if (where.valueDue && (word == "nan" || word == "inf" || word == "infinity"))
        message += " (NaN and Infinity are not JSON: give a number, or leave out the field if it is optional)";
    }
    throw api::ApiError(400, "invalid_json", where.pointer, message);
  }
}

}  // namespace appell::api
