// `appell report`: a static HTML page of one trajectory (pose snapshots, energy and force
// plots as inline SVG with axes and units, the summary and limit warnings) that opens from
// disk without a server.
#pragma once

#include <string>
#include <vector>

#include "model/catalog.hpp"

namespace appell::app {

extern const char* const kReportUsage;

// args: the arguments after "report". Returns the exit status: 0, 2 for bad input (one line
// "appell report: …" on standard error), 1 if writing or rendering fails.
int reportCommand(const std::vector<std::string>& args, const model::ModelCatalog& catalog);

}  // namespace appell::app
