// `appell render`: a pose or a trajectory's poses as PNG files (see kRenderUsage).
#pragma once

#include <string>
#include <vector>

#include "model/catalog.hpp"

namespace appell::app {

extern const char* const kRenderUsage;

// args: the arguments after "render". Returns the exit status: 0, 2 for bad input (one line
// "appell render: …" on standard error), 1 if the renderer itself fails.
int renderCommand(const std::vector<std::string>& args, const model::ModelCatalog& catalog);

}  // namespace appell::app
