// Line charts as inline SVG (axes, ticks, units, legend) for the static report.
#pragma once

#include <string>
#include <vector>

namespace appell::app {

struct PlotSeries {
  std::string name;
  std::vector<double> values;  // one per x
  std::string colour;          // CSS colour
};

struct Plot {
  std::string title;
  std::string xLabel;  // with its unit, e.g. "time (s)"
  std::string yLabel;  // with its unit
  std::vector<double> x;
  std::vector<PlotSeries> series;
  int width = 560, height = 260;  // px
};

std::string svgLinePlot(const Plot& plot);

// Round tick positions from at or below `low` to at or above `high`: about `count` steps of
// 1, 2 or 5 × 10^k.
std::vector<double> niceTicks(double low, double high, int count = 5);

// Escapes &, <, >, " for HTML and SVG text.
std::string escapeXml(const std::string& text);

}  // namespace appell::app
