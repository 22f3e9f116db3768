// Checks of the API's refusals, shared by the request suites.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "api/errors.hpp"

namespace appell::test {

// f() throws an ApiError with a 4xx status that names `field`, its message holding `saying`.
template <class F>
::testing::AssertionResult refusedAt(F f, const std::string& field, const std::string& saying = "") {
  try {
    f();
  } catch (const api::ApiError& e) {
    if (e.field == field && e.status >= 400 && e.status < 500 && std::string(e.what()).find(saying) != std::string::npos)
      return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "status " << e.status << " at \"" << e.field << "\", expected a 4xx at \"" << field
                                         << "\" saying \"" << saying << "\": " << e.what();
  }
  return ::testing::AssertionFailure() << "no error, expected a 4xx at \"" << field << "\"";
}

}  // namespace appell::test
