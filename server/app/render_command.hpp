// `appell render`: a pose or a trajectory's poses as PNG files (see kRenderUsage).
#pragma once

#include <string>
#include <vector>

#include "api/render_request.hpp"
#include "model/catalog.hpp"

namespace appell::app {

// What a picture of `robot` does not show as the description says, on standard error as
// "appell <command>: warning: …": the model's warnings (a mimic joint held, an undefined
// material, …) and the meshes that could not be read (their links drawn as inertia boxes).
void warnOfRobot(const api::RenderRobot& robot, const std::string& command);

extern const char* const kRenderUsage;

// args: the arguments after "render". Returns the exit status: 0, 2 for bad input (one line
// "appell render: …" on standard error), 1 if the renderer itself fails.
int renderCommand(const std::vector<std::string>& args, const model::ModelCatalog& catalog);

}  // namespace appell::app
