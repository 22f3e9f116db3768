#include "api/csv_table.hpp"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "api/json_fields.hpp"

namespace appell::api {
namespace {

std::string trimmed(const std::string& cell) {
  const auto first = cell.find_first_not_of(" \t\r");
  if (first == std::string::npos) return {};
  return cell.substr(first, cell.find_last_not_of(" \t\r") - first + 1);
}

}  // namespace

CsvTable readCsvTable(const std::string& text, const std::string& pointer, int columns, const std::string& meaning,
                      int maxRows) {
  CsvTable table;
  std::vector<double> values;
  std::istringstream lines(text);
  std::string line;
  int rows = 0;
  for (int number = 1; std::getline(lines, line); ++number) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::vector<std::string> cells;
    std::istringstream fields(line);
    for (std::string cell; std::getline(fields, cell, ',');) cells.push_back(trimmed(cell));
    std::vector<double> numbers;
    bool numeric = true;
    for (const std::string& cell : cells) {
      char* end = nullptr;
      const double x = std::strtod(cell.c_str(), &end);
      numeric = numeric && !cell.empty() && *end == '\0';
      numbers.push_back(x);
    }
    const std::string at = "line " + std::to_string(number) + ": ";
    if (!numeric && rows == 0 && table.header.empty()) {
      table.header = cells;
      continue;
    }
    if (!numeric) invalidValue(pointer, at + "not a list of numbers");
    if (static_cast<int>(numbers.size()) != columns)
      invalidValue(pointer, at + "expected " + std::to_string(columns) + " numbers (" + meaning + "), got " +
                                std::to_string(numbers.size()));
    for (double x : numbers)
      if (!std::isfinite(x)) invalidValue(pointer, at + "not finite");
    if (rows >= maxRows) invalidValue(pointer, "more than " + std::to_string(maxRows) + " samples");
    values.insert(values.end(), numbers.begin(), numbers.end());
    ++rows;
  }
  table.rows = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(values.data(), rows, columns);
  return table;
}

}  // namespace appell::api
