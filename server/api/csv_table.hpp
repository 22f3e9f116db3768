// Numeric CSV text, as requests carry it (measured trajectories, accelerometer series).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace appell::api {

struct CsvTable {
  std::vector<std::string> header;  // the names of a first line that is not numeric; empty if none
  Eigen::MatrixXd rows;             // one row per data line
  Eigen::MatrixXd low;              // what each cell's decimal text holds beyond rows' double (x − rows)
  std::vector<std::string> text;    // a logger's file: per column, its first cell that is not a number ("" if none)
  std::vector<int> textRow;         // and its data row
};

// Reads `text`: decimal numbers separated by commas (or semicolons, tabs, or runs of spaces: the
// file's first line decides, and a file of tabs that only align is read as of spaces; cells may be in double quotes, RFC 4180's, and hold the separator
// there), `columns` on every line (`meaning` says what they are, for the message:
// "time, then one per joint"; ≤ 0: a logger's file, as many as the first data line has, empty
// cells, and cells of text (a frame_id, a joint's name), read as NaN — csvFiniteColumn checks
// the columns used); blank lines and lines starting
// with '#' are skipped, and so is a first line that is not numeric (the header, which then
// names every column). A UTF-8 byte order mark is skipped. Every number must be
// finite; at most maxRows data lines. Throws ApiError 422 naming `pointer` and the line.
CsvTable readCsvTable(const std::string& text, const std::string& pointer, int columns, const std::string& meaning,
                      int maxRows);

// Column `column` of the table, every value finite (else a 422 naming `pointer`, the row and the column).
Eigen::VectorXd csvFiniteColumn(const CsvTable& table, int column, const std::string& pointer);

// Column `column` less its first value, to the digits the text gives (stamps of 19 digits, epoch
// nanoseconds or seconds with nine decimals, keep their nanoseconds), every value finite.
Eigen::VectorXd csvColumnSinceFirst(const CsvTable& table, int column, const std::string& pointer);

// A 422 naming `pointer`: the header names `name` in columns first and second (from 0).
[[noreturn]] void csvNamedTwice(const std::string& name, int first, int second, const std::string& pointer);

// The index of the header's column `name`, -1 if it has none; a 422 naming `pointer` when the
// header names it twice (which column is meant cannot be told).
int csvHeaderColumn(const CsvTable& table, const std::string& name, const std::string& pointer);

// The index of the header's column `name`; a 422 naming `pointer` (and the header's names) when
// there is no header, it has no such column or names it twice.
int csvColumn(const CsvTable& table, const std::string& name, const std::string& pointer);

// A column's name and the unit its end states: "_ms", "[ms]", "(ms)", " ms", " [ms]" with a unit
// of ns, us, ms, s (time), rad, deg (angle) or m; no unit: the name as it is, unit "".
struct CsvNamedUnit {
  std::string name;
  std::string_view unit;
};
CsvNamedUnit csvSplitUnit(const std::string& name);

// The time unit (seconds per unit) a column's name states: rostopic's "%time" and
// "field.header.stamp" (`rostopic echo -p`: nanoseconds), or a suffix of a time unit as
// csvSplitUnit reads it; 0 if none.
double csvTimeUnitOfName(const std::string& name);

// Whether a column's name says it is the time: %time (rostopic's), timestamp, time, __time
// (PlotJuggler's), stamp, field.header.stamp in any case, or t; a time unit after it or not.
// The rank of the name (the lower, the more it is meant, in that order), -1 if none.
int csvTimeNameRank(const std::string& name);

// "units": {"time": "s" | "ms" | "us" | "ns", "angle": "rad" | "deg"} (null field: s and rad):
// seconds per time unit, radians per angle unit. Throws ApiError naming the field.
struct CsvUnits {
  double time = 1, angle = 1;
  bool timeGiven = false, angleGiven = false;
};
CsvUnits readCsvUnits(const nlohmann::json* field, const std::string& pointer, bool withAngle);

}  // namespace appell::api
