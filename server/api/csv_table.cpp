#include "api/csv_table.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <cstdlib>
#include <sstream>

#include "api/json_fields.hpp"

namespace appell::api {
namespace {

// The separator of a file, from its first line (the header, or the first data line): a
// semicolon if it has one outside double quotes (a spreadsheet's, whose numbers may hold
// decimal commas), else a comma, else a tab (each one a separator: names may hold spaces, and
// two tabs an empty cell), else spaces (UR's RTDE record.py writes them; a run is one). One
// for the whole file, so that a cell of text holding another separator cannot change it for its line.
char separatorOf(const std::string& line) {
  bool quoted = false, comma = false, tab = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    else if (!quoted && c == ';') return ';';
    else if (!quoted && c == ',') comma = true;
    else if (!quoted && c == '\t') tab = true;
  }
  return comma ? ',' : tab ? '\t' : ' ';
}

// The cells of a line, as RFC 4180 has them: a cell in double quotes may hold the separator,
// and "" for a quote; spaces around a cell are not part of it.
std::vector<std::string> cellsOf(const std::string& line, char separator) {
  std::vector<std::string> cells;
  std::string cell;
  bool quoted = false, wasQuoted = false;
  const auto finish = [&] {
    if (!wasQuoted) {  // without the spaces around it
      const auto first = cell.find_first_not_of(" \t\r");
      cell = first == std::string::npos ? std::string() : cell.substr(first, cell.find_last_not_of(" \t\r") - first + 1);
    }
    cells.push_back(std::move(cell));
    cell.clear();
    wasQuoted = false;
  };
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c != '"') cell += c;
      else if (i + 1 < line.size() && line[i + 1] == '"') cell += '"', ++i;
      else quoted = false;
    } else if (c == '"' && cell.find_first_not_of(" \t") == std::string::npos) {
      cell.clear();
      quoted = wasQuoted = true;
    } else if (separator == ' ' ? (c == ' ' || c == '\t' || c == '\r') : c == separator) {  // a CRLF line's CR too
      if (separator == ' ' && cell.empty() && !wasQuoted) continue;  // a run of spaces is one separator
      finish();
    } else if (!(wasQuoted && (c == ' ' || c == '\t' || c == '\r'))) {
      cell += c;
    }
  }
  if (separator != ' ' || !cell.empty() || wasQuoted) finish();
  return cells;
}

// A decimal number as loggers write it (sign, digits, a point, an exponent), or inf and nan:
// what strtod reads besides (hexadecimal, "0x10") is not one.
bool isDecimal(const std::string& cell) {
  std::size_t i = cell[0] == '+' || cell[0] == '-' ? 1 : 0;
  const std::string rest = cell.substr(i);
  if (rest == "inf" || rest == "nan" || rest == "infinity" || rest == "Inf" || rest == "NaN" || rest == "Infinity") return true;
  bool digits = false;
  for (; i < cell.size() && std::isdigit(static_cast<unsigned char>(cell[i])); ++i) digits = true;
  if (i < cell.size() && cell[i] == '.')
    for (++i; i < cell.size() && std::isdigit(static_cast<unsigned char>(cell[i])); ++i) digits = true;
  if (!digits) return false;
  if (i < cell.size() && (cell[i] == 'e' || cell[i] == 'E')) {
    ++i;
    if (i < cell.size() && (cell[i] == '+' || cell[i] == '-')) ++i;
    bool exponent = false;
    for (; i < cell.size() && std::isdigit(static_cast<unsigned char>(cell[i])); ++i) exponent = true;
    if (!exponent) return false;
  }
  return i == cell.size();
}

// readCsvTable with the separator `separator` (0: the first line's), which it sets.
CsvTable readCsvTableWith(const std::string& text, const std::string& pointer, int columns, const std::string& meaning,
                          int maxRows, char& separator) {
  CsvTable table;
  std::vector<double> values, lows;
  const bool flexible = columns <= 0;  // a logger's CSV: empty cells (libfranka's) read as NaN
  std::istringstream lines(text.rfind("\xEF\xBB\xBF", 0) == 0 ? text.substr(3) : text);  // without a UTF-8 byte order mark
  std::string line;
  int rows = 0;
  for (int number = 1; std::getline(lines, line); ++number) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    if (separator == 0) separator = separatorOf(line);
    const std::vector<std::string> cells = cellsOf(line, separator);
    std::vector<double> numbers, low;
    std::vector<bool> isNumber;
    for (std::string cell : cells) {
      const auto first = cell.find_first_not_of(" \t");  // a quoted number's spaces inside its quotes
      cell = first == std::string::npos ? std::string() : cell.substr(first, cell.find_last_not_of(" \t") - first + 1);
      // where the separator is not a comma, a decimal comma (a spreadsheet's in much of Europe: "0,5;1,25")
      if (separator != ',' && std::count(cell.begin(), cell.end(), ',') == 1) std::replace(cell.begin(), cell.end(), ',', '.');
      const bool ok = !cell.empty() && isDecimal(cell);
      const double x = ok ? std::strtod(cell.c_str(), nullptr) : 0.0;  // the nearest double, rounded once
      isNumber.push_back(ok || (cell.empty() && flexible));  // a logger's empty cell (libfranka's): NaN
      numbers.push_back(ok ? x : std::numeric_limits<double>::quiet_NaN());
      // what the text holds beyond it, from 64 bits (19 digits)
      low.push_back(ok && std::isfinite(x) ? static_cast<double>(std::strtold(cell.c_str(), nullptr) - x) : 0.0);
    }
    const bool numeric = std::all_of(isNumber.begin(), isNumber.end(), [](bool b) { return b; });
    const std::string at = "line " + std::to_string(number) + ": ";
    if (!numeric && rows == 0 && table.header.empty()) {
      table.header = cells;
      continue;
    }
    if (!numeric && flexible)  // a logger's cells of text: NaN, the first of each column kept for the message
      for (std::size_t c = 0; c < cells.size(); ++c) {
        if (isNumber[c] || cells[c].empty()) continue;
        if (table.text.size() <= c) table.text.resize(c + 1), table.textRow.resize(c + 1, 0);
        if (table.text[c].empty()) table.text[c] = cells[c], table.textRow[c] = rows;
      }
    if (!numeric && !flexible) invalidValue(pointer, at + "not a list of numbers");
    if (columns <= 0 && rows == 0) {  // the first data line sets the count, which the header's must be
      columns = static_cast<int>(numbers.size());
      if (!table.header.empty() && table.header.size() != numbers.size())
        invalidValue(pointer, at + "the header names " + std::to_string(table.header.size()) + " columns, this line holds " +
                                  std::to_string(numbers.size()));
    }
    if (static_cast<int>(numbers.size()) != columns)
      invalidValue(pointer, at + "expected " + std::to_string(columns) + " numbers (" + meaning + "), got " +
                                std::to_string(numbers.size()));
    for (double x : numbers)
      if (!std::isfinite(x) && !flexible) invalidValue(pointer, at + "not finite");
    if (rows >= maxRows) invalidValue(pointer, "more than " + std::to_string(maxRows) + " samples");
    values.insert(values.end(), numbers.begin(), numbers.end());
    lows.insert(lows.end(), low.begin(), low.end());
    ++rows;
  }
  if (rows == 0 && columns <= 0) columns = static_cast<int>(table.header.size());  // a header alone
  if (!table.header.empty() && static_cast<int>(table.header.size()) != columns && rows > 0)
    invalidValue(pointer, "the header names " + std::to_string(table.header.size()) + " columns, the lines hold " +
                              std::to_string(columns));
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  table.rows = Eigen::Map<const RowMajor>(values.data(), rows, std::max(columns, 0));
  table.low = Eigen::Map<const RowMajor>(lows.data(), rows, std::max(columns, 0));
  table.text.resize(std::max(columns, 0));
  table.textRow.resize(std::max(columns, 0), 0);
  return table;
}

}  // namespace

CsvTable readCsvTable(const std::string& text, const std::string& pointer, int columns, const std::string& meaning,
                      int maxRows) {
  char separator = 0;
  try {
    return readCsvTableWith(text, pointer, columns, meaning, maxRows, separator);
  } catch (const ApiError&) {
    if (separator != '\t') throw;
    // tabs that align rather than separate (runs of them, a trailing one, a header over
    // space-separated lines): the file read as whitespace-separated, as before tabs were cells
    try {
      char whitespace = ' ';
      return readCsvTableWith(text, pointer, columns, meaning, maxRows, whitespace);
    } catch (const ApiError&) {
    }
    throw;
  }
}

void csvNamedTwice(const std::string& name, int first, int second, const std::string& pointer) {
  invalidValue(pointer, "the CSV's header names \"" + name + "\" twice (columns " + std::to_string(first + 1) + " and " +
                            std::to_string(second + 1) + "): which one is meant cannot be told; name its columns apart, or give \"columns\"");
}

Eigen::VectorXd csvFiniteColumn(const CsvTable& table, int column, const std::string& pointer) {
  const std::string name =
      column < static_cast<int>(table.header.size()) ? "\"" + table.header[column] + "\"" : std::to_string(column + 1);
  if (!table.text[column].empty())
    invalidValue(pointer, "data row " + std::to_string(table.textRow[column] + 1) + ": column " + name + " holds \"" +
                              table.text[column] + "\", not a number");
  for (Eigen::Index r = 0; r < table.rows.rows(); ++r)
    if (!std::isfinite(table.rows(r, column)))
      invalidValue(pointer, "data row " + std::to_string(r + 1) + ": column " + name + " is empty or not a finite number");
  return table.rows.col(column);
}

Eigen::VectorXd csvColumnSinceFirst(const CsvTable& table, int column, const std::string& pointer) {
  const Eigen::VectorXd high = csvFiniteColumn(table, column, pointer);
  if (high.size() == 0) return high;
  // (hi − hi₀) is exact for values within a factor of 2 of each other (Sterbenz), as stamps are
  return (high.array() - high(0)) + (table.low.col(column).array() - table.low(0, column));
}

int csvHeaderColumn(const CsvTable& table, const std::string& name, const std::string& pointer) {
  int found = -1;
  for (std::size_t c = 0; c < table.header.size(); ++c) {
    if (table.header[c] != name) continue;
    if (found >= 0) csvNamedTwice(name, found, static_cast<int>(c), pointer);
    found = static_cast<int>(c);
  }
  return found;
}

int csvColumn(const CsvTable& table, const std::string& name, const std::string& pointer) {
  if (const int c = csvHeaderColumn(table, name, pointer); c >= 0) return c;
  std::string names;
  for (const std::string& h : table.header) names += (names.empty() ? "" : ", ") + h;
  invalidValue(pointer, table.header.empty() ? "the CSV has no header line to find \"" + name + "\" in"
                                             : "the CSV has no column \"" + name + "\" (its columns: " + names + ")");
}

CsvNamedUnit csvSplitUnit(const std::string& name) {
  for (const char* unit : {"ns", "us", "ms", "s", "rad", "deg", "m"})
    for (const std::string& suffix : {std::string("_") + unit, std::string("[") + unit + "]", std::string("(") + unit + ")",
                                      std::string(" ") + unit})
      if (name.size() > suffix.size() && name.ends_with(suffix)) {
        const std::string rest = name.substr(0, name.size() - suffix.size());
        const auto last = rest.find_last_not_of(' ');
        if (last != std::string::npos) return {rest.substr(0, last + 1), unit};
      }
  return {name, ""};
}

namespace {

// A column's name without the time unit it states (a length or an angle is not one: "time_m" stays whole).
CsvNamedUnit splitTimeUnit(const std::string& name) {
  const CsvNamedUnit split = csvSplitUnit(name);
  if (split.unit == "ns" || split.unit == "us" || split.unit == "ms" || split.unit == "s") return split;
  return {name, ""};
}

}  // namespace

double csvTimeUnitOfName(const std::string& name) {
  const CsvNamedUnit split = splitTimeUnit(name);
  if (split.unit.empty())  // rostopic echo -p's receipt time and header stamps: nanoseconds
    return name == "%time" || name == "field.header.stamp" ? 1e-9 : 0.0;
  return split.unit == "ns" ? 1e-9 : split.unit == "us" ? 1e-6 : split.unit == "ms" ? 1e-3 : 1.0;
}

int csvTimeNameRank(const std::string& name) {
  const std::string base = splitTimeUnit(name).name;
  if (base.size() == 1 && base[0] == 't') return 6;  // one letter: only as written (a "T" may be a temperature), after the words
  std::string lower = base;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const char* names[] = {"%time", "timestamp", "time", "__time", "stamp", "field.header.stamp"};
  for (int rank = 0; rank < static_cast<int>(std::size(names)); ++rank)
    if (lower == names[rank]) return rank;
  return -1;
}

CsvUnits readCsvUnits(const json* field, const std::string& pointer, bool withAngle) {
  CsvUnits units;
  if (field == nullptr) return units;
  expectKeys(expectObject(*field, pointer), pointer, withAngle ? std::vector<std::string_view>{"time", "angle"}
                                                                : std::vector<std::string_view>{"time"});
  if (const json* t = member(*field, pointer, "time")) {
    units.timeGiven = true;
    const std::string& unit = readString(*t, pointer + "/time");
    units.time = unit == "s" ? 1 : unit == "ms" ? 1e-3 : unit == "us" ? 1e-6 : unit == "ns" ? 1e-9 : 0;
    if (units.time == 0) invalidValue(pointer + "/time", "expected \"s\", \"ms\", \"us\" or \"ns\", got \"" + unit + "\"");
  }
  if (const json* a = member(*field, pointer, "angle")) {
    units.angleGiven = true;
    const std::string& unit = readString(*a, pointer + "/angle");
    units.angle = unit == "rad" ? 1 : unit == "deg" ? M_PI / 180 : 0;
    if (units.angle == 0) invalidValue(pointer + "/angle", "expected \"rad\" or \"deg\", got \"" + unit + "\"");
  }
  return units;
}

}  // namespace appell::api
