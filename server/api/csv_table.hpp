// Numeric CSV text, as requests carry it (measured trajectories, accelerometer series).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace appell::api {

struct CsvTable {
  std::vector<std::string> header;  // the names of a first line that is not numeric; empty if none
  Eigen::MatrixXd rows;             // one row per data line
};

// Reads `text`: comma-separated numbers, `columns` on every line (`meaning` says what they
// are, for the message: "time, then one per joint"); blank lines and lines starting with '#'
// are skipped, and so is a first line that is not numeric (the header). Every number must be
// finite; at most maxRows data lines. Throws ApiError 422 naming `pointer` and the line.
CsvTable readCsvTable(const std::string& text, const std::string& pointer, int columns, const std::string& meaning,
                      int maxRows);

}  // namespace appell::api
