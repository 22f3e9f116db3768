// Request bodies parsed safely: UTF-8 checked and the nesting depth bounded by a cheap scan
// before nlohmann's parser runs, so that no input can exhaust the stack (nlohmann's value
// destructor and dump() recurse over nesting, and so do the handlers reading the value).
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string_view>

namespace appell::api {

// The nesting of arrays and objects a request may have, on the command line and over HTTP.
inline constexpr int kMaxJsonDepth = 64;

// The offset of the first byte of `text` that is not well-formed UTF-8 (overlong forms,
// surrogates and code points above U+10FFFF included), or npos when all of it is.
std::size_t invalidUtf8Offset(std::string_view text);

// The deepest nesting of arrays and objects in JSON text, brackets inside strings ignored.
// Stops scanning as soon as the depth exceeds `limit` (returns limit + 1 then).
int jsonNestingDepth(std::string_view text, int limit);

// Parses a request (an HTTP body, a file, a --jsonl line). Throws api::ApiError 400 with code "invalid_utf8", "too_deep"
// (more than maxDepth nested arrays/objects) or "invalid_json" (syntax, NaN/Infinity,
// numbers that overflow a double, lone surrogate escapes, empty body).
nlohmann::json parseJsonBody(std::string_view text, int maxDepth);

}  // namespace appell::api
