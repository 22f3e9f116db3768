// Checks of the API's refusals, shared by the request suites.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "api/errors.hpp"

namespace appell::test {

// f() throws an ApiError with a 4xx status that names `field`.
template <class F>
::testing::AssertionResult refusedAt(F f, const std::string& field) {
  try {
    f();
  } catch (const api::ApiError& e) {
    if (e.field == field && e.status >= 400 && e.status < 500) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "status " << e.status << " at \"" << e.field << "\", expected a 4xx at \"" << field
                                         << "\": " << e.what();
  }
  return ::testing::AssertionFailure() << "no error, expected a 4xx at \"" << field << "\"";
}

}  // namespace appell::test
