// The bundled models of the source tree, read once per test program.
#pragma once

#include "model/catalog.hpp"

namespace appell::test {

inline const model::ModelCatalog& bundledCatalog() {
  static const model::ModelCatalog instance(APPELL_SOURCE_DIR "/models");
  return instance;
}

}  // namespace appell::test
