#include "app/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace appell::app {
namespace {

std::string label(double v) {
  char buffer[32];
  if (v != 0 && (std::abs(v) >= 1e5 || std::abs(v) < 1e-3)) {
    std::snprintf(buffer, sizeof buffer, "%.3g", v);
  } else {
    std::snprintf(buffer, sizeof buffer, "%g", std::abs(v) < 1e-12 ? 0.0 : v);
  }
  return buffer;
}

}  // namespace

std::string escapeXml(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::vector<double> niceTicks(double low, double high, int count) {
  if (!(high > low)) high = low + 1;
  const double raw = (high - low) / std::max(count, 1);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * magnitude >= raw) {
      step = m * magnitude;
      break;
    }
  std::vector<double> ticks;
  const long first = std::lround(std::floor(low / step + 1e-9)), last = std::lround(std::ceil(high / step - 1e-9));
  for (long k = first; k <= last; ++k) ticks.push_back(static_cast<double>(k) * step);
  return ticks;
}

std::string svgLinePlot(const Plot& plot) {
  const double left = 72, right = 16, top = 28, bottom = 44;
  const double w = plot.width - left - right, h = plot.height - top - bottom;
  double xMin = plot.x.empty() ? 0 : plot.x.front(), xMax = plot.x.empty() ? 1 : plot.x.back();
  if (!(xMax > xMin)) xMax = xMin + 1;
  double yMin = 0, yMax = 0;
  bool first = true;
  for (const auto& s : plot.series)
    for (double v : s.values) {
      if (!std::isfinite(v)) continue;
      yMin = first ? v : std::min(yMin, v);
      yMax = first ? v : std::max(yMax, v);
      first = false;
    }
  if (!(yMax > yMin)) yMax = yMin + 1;
  const std::vector<double> yTicks = niceTicks(yMin, yMax), xTicks = niceTicks(xMin, xMax, 6);
  yMin = yTicks.front();
  yMax = yTicks.back();
  auto px = [&](double x) { return left + (x - xMin) / (xMax - xMin) * w; };
  auto py = [&](double y) { return top + (yMax - y) / (yMax - yMin) * h; };

  std::ostringstream svg;
  svg.precision(5);
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << plot.width << "\" height=\"" << plot.height
      << "\" viewBox=\"0 0 " << plot.width << " " << plot.height << "\" font-family=\"sans-serif\" font-size=\"11\">\n"
      << "<text x=\"" << left << "\" y=\"16\" font-size=\"13\" font-weight=\"bold\">" << escapeXml(plot.title) << "</text>\n";
  for (double t : yTicks) {
    svg << "<line x1=\"" << left << "\" x2=\"" << left + w << "\" y1=\"" << py(t) << "\" y2=\"" << py(t)
        << "\" stroke=\"#e3e3e3\"/>\n<text x=\"" << left - 6 << "\" y=\"" << py(t) + 4 << "\" text-anchor=\"end\">"
        << label(t) << "</text>\n";
  }
  for (double t : xTicks) {
    if (t < xMin - 1e-12 || t > xMax + 1e-12) continue;
    svg << "<line x1=\"" << px(t) << "\" x2=\"" << px(t) << "\" y1=\"" << top + h << "\" y2=\"" << top + h + 4
        << "\" stroke=\"#444\"/>\n<text x=\"" << px(t) << "\" y=\"" << top + h + 16 << "\" text-anchor=\"middle\">"
        << label(t) << "</text>\n";
  }
  svg << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << w << "\" height=\"" << h
      << "\" fill=\"none\" stroke=\"#444\"/>\n"
      << "<text x=\"" << left + w / 2 << "\" y=\"" << plot.height - 8 << "\" text-anchor=\"middle\">"
      << escapeXml(plot.xLabel) << "</text>\n"
      << "<text transform=\"translate(14 " << top + h / 2 << ") rotate(-90)\" text-anchor=\"middle\">"
      << escapeXml(plot.yLabel) << "</text>\n";
  double legendX = left + 8;
  for (const auto& s : plot.series) {
    svg << "<polyline fill=\"none\" stroke=\"" << s.colour << "\" stroke-width=\"1.6\" points=\"";
    for (std::size_t i = 0; i < s.values.size() && i < plot.x.size(); ++i) svg << px(plot.x[i]) << "," << py(s.values[i]) << " ";
    svg << "\"/>\n";
    if (plot.series.size() > 1) {
      svg << "<line x1=\"" << legendX << "\" x2=\"" << legendX + 14 << "\" y1=\"" << top + 12 << "\" y2=\"" << top + 12
          << "\" stroke=\"" << s.colour << "\" stroke-width=\"2\"/><text x=\"" << legendX + 18 << "\" y=\"" << top + 16
          << "\">" << escapeXml(s.name) << "</text>\n";
      legendX += 24 + 7 * static_cast<double>(s.name.size());
    }
  }
  svg << "</svg>\n";
  return svg.str();
}

}  // namespace appell::app
