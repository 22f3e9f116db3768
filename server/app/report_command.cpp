#include "app/report_command.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>

#include "api/energy_request.hpp"
#include "api/errors.hpp"
#include "api/json_body.hpp"
#include "api/model_source.hpp"
#include "api/presets.hpp"
#include "api/render_request.hpp"
#include "app/render_command.hpp"
#include "app/svg_plot.hpp"
#include "render/png.hpp"
#include "trajectory/validation.hpp"

namespace appell::app {

const char* const kReportUsage =
    "usage: appell report (--preset NAME | --request FILE) --out DIR [--frames N]\n"
    "  writes DIR/index.html (opens from disk), DIR/pose_K.png (N snapshots, default 5)\n"
    "  and DIR/<plot>.svg: E^(0..3), and Q, dQ/dt, d²Q/dt² per joint\n";

namespace {

using nlohmann::json;

const char* const kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"};

std::vector<double> column(const json& rows, std::size_t j) {
  std::vector<double> out;
  for (const json& row : rows) out.push_back(row[j].get<double>());
  return out;
}

std::string number(double v) { return trajectory::formatNumber(v, 4); }

struct Options {
  json request;
  std::string title, out;
  int frames = 5;
};

int usageError(const std::string& message) {
  std::cerr << "appell report: " << message << "\n" << kReportUsage;
  return 2;
}

}  // namespace

int reportCommand(const std::vector<std::string>& args, const model::ModelCatalog& catalog) {
  Options o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help") {
      std::cout << kReportUsage;
      return 0;
    }
    if (i + 1 >= args.size()) return usageError(a + " needs a value");
    const std::string& v = args[++i];
    if (a == "--preset") {
      o.request = {{"preset", v}};
      o.title = v;
    } else if (a == "--request") {
      std::ifstream in(v, std::ios::binary);
      if (!in) return usageError("cannot read " + v);
      try {
        o.request = api::parseJsonBody(std::string(std::istreambuf_iterator<char>(in), {}), api::kMaxJsonDepth);
        api::resolveModelBeside(o.request, v);
      } catch (const api::ApiError& e) {
        return usageError(v + ": " + e.what());
      }
      o.title = std::filesystem::path(v).stem().string();
    } else if (a == "--out") {
      o.out = v;
    } else if (a == "--frames") {
      try {
        o.frames = std::stoi(v);
      } catch (const std::exception&) {
        return usageError("--frames: expected a whole number, got " + v);
      }
    } else {
      return usageError("unknown flag " + a);
    }
  }
  if (o.request.is_null()) return usageError("give --preset NAME or --request FILE");
  if (o.out.empty()) return usageError("give --out DIR");

  json response;
  std::vector<std::pair<double, std::string>> poses;  // time, file
  try {
    response = api::energy(o.request, catalog);
    std::error_code ec;
    std::filesystem::create_directories(o.out, ec);
    if (!std::filesystem::is_directory(o.out, ec)) return usageError("--out: cannot create the directory \"" + o.out + "\"");
    json view = api::expandPreset(o.request);
    view["width"] = 360;
    view["height"] = 270;
    const api::RenderRobot robot = api::resolveRenderRobot(view, catalog);
    warnOfRobot(robot, "report");
    api::renderTrajectory(view, o.frames, robot, api::sharedRenderer(),
                          [&](int k, double t, const Eigen::VectorXd&, const render::Image& image) {
                            const std::string file = "pose_" + std::to_string(k) + ".png";
                            render::writePng(o.out + "/" + file, image);
                            poses.emplace_back(t, file);
                          });
  } catch (const api::ApiError& e) {
    std::cerr << "appell report: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "appell report: " << e.what() << '\n';
    return 1;
  }

  const std::vector<double> time = response["time"].get<std::vector<double>>();
  const json& joints = response["joints"];
  std::ostringstream html;
  std::string title = o.title;
  for (const json& preset : api::presetList())
    if (preset["id"] == o.title) title = preset["title"].get<std::string>();
  html << "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << escapeXml(title)
       << " — Appell report</title>\n<style>body{font-family:sans-serif;max-width:1180px;margin:24px auto;color:#222}"
          "h1{font-size:22px}h2{font-size:17px;margin-top:28px}table{border-collapse:collapse}"
          "td,th{border:1px solid #ccc;padding:4px 10px;text-align:right}th{background:#f4f4f4}"
          ".poses{display:flex;gap:8px;flex-wrap:wrap}.poses figure{margin:0}figcaption{text-align:center;font-size:12px}"
          ".plots{display:flex;flex-wrap:wrap;gap:8px}.warn{color:#a40000}</style></head><body>\n"
       << "<h1>" << escapeXml(title) << "</h1>\n";
  for (const json& preset : api::presetList())
    if (preset["id"] == o.title) html << "<p>" << escapeXml(preset["description"].get<std::string>()) << "</p>\n";

  html << "<h2>Poses</h2><div class=\"poses\">";
  for (const auto& [t, file] : poses)
    html << "<figure><img src=\"" << file << "\" width=\"360\" height=\"270\" alt=\"pose at t = " << number(t)
         << " s\"><figcaption>t = " << number(t) << " s</figcaption></figure>";
  html << "</div>\n<h2>Summary</h2>\n<table><tr><th>energy</th><th>peak</th><th>at (s)</th><th>time integral</th></tr>\n";
  const json& units = response["units"]["energy"];
  for (const auto& [p, s] : response["summary"]["energy"].items())
    html << "<tr><td>E<sup>(" << p << ")</sup></td><td>" << number(s["peak"].get<double>()) << " " << units[p].get<std::string>()
         << "</td><td>" << number(s["peak_time"].get<double>()) << "</td><td>" << number(s["integral"].get<double>()) << " "
         << units[p].get<std::string>() << "·s</td></tr>\n";
  html << "</table>\n<table style=\"margin-top:12px\"><tr><th>joint</th><th>peak |Q|</th><th>peak |dQ/dt|</th><th>peak |d²Q/dt²|</th></tr>\n";
  // A peak below 1e-9 of its column's largest is rounding (as in the visualizer): ≈ 0.
  const json& forcePeaks = response["summary"]["generalized_force"];
  for (std::size_t j = 0; j < joints.size(); ++j) {
    html << "<tr><td>" << escapeXml(joints[j].get<std::string>()) << "</td>";
    for (const char* k : {"0", "1", "2"}) {
      double largest = 0;
      for (const json& f : forcePeaks[k]) largest = std::max(largest, std::abs(f["peak"].get<double>()));
      const double peak = forcePeaks[k][j]["peak"].get<double>();
      html << "<td>" << (peak != 0 && std::abs(peak) <= 1e-9 * largest ? "≈ 0" : number(peak)) << "</td>";
    }
    html << "</tr>\n";
  }
  html << "</table><p>N·m for revolute joints, N for prismatic; per s and s² for the rates; ≈ 0: below 10⁻⁹ of the "
          "column's largest, rounding.</p>\n<h2>Limit warnings</h2>\n";
  if (response["warnings"].empty()) html << "<p>None: every joint stays within its position and speed limits.</p>\n";
  for (const json& w : response["warnings"]) html << "<p class=\"warn\">" << escapeXml(w["message"].get<std::string>()) << "</p>\n";

  auto emit = [&](const std::string& file, const Plot& plot) {
    const std::string svg = svgLinePlot(plot);
    std::ofstream(o.out + "/" + file) << svg;
    html << svg;
  };
  html << "<h2>Acceleration energies</h2><div class=\"plots\">\n";
  const char* names[] = {"kinetic energy", "acceleration energy (Gibbs–Appell)", "jerk energy", "snap energy"};
  for (const auto& [p, values] : response["energy"].items()) {
    const int order = std::stoi(p);
    const std::string symbol = "E^(" + p + ")";
    const std::string name = order < 4 ? std::string(names[order]) + " " + symbol : symbol;
    emit("energy_" + p + ".svg", {name, "time (s)", symbol + " (" + units[p].get<std::string>() + ")", time,
                                  {{name, values.get<std::vector<double>>(), kColours[order % 8]}}});
  }
  html << "</div>\n<h2>Generalized forces and their rates</h2><div class=\"plots\">\n";
  const char* forceNames[] = {"Q", "dQ/dt", "d²Q/dt²"};
  const char* forceUnits[] = {"N·m", "N·m/s", "N·m/s²"};
  for (int k = 0; k < 3; ++k) {
    Plot plot{std::string(forceNames[k]) + " per joint", "time (s)", std::string(forceNames[k]) + " (" + forceUnits[k] + ")", time, {}};
    for (std::size_t j = 0; j < joints.size(); ++j)
      plot.series.push_back({joints[j].get<std::string>(), column(response["generalized_force"][std::to_string(k)], j), kColours[j % 8]});
    emit("generalized_force_" + std::to_string(k) + ".svg", plot);
  }
  html << "</div>\n<p style=\"color:#666;font-size:12px\">Written by appell report. E<sup>(p)</sup> = ½ Σ ∫ |r<sup>(p+1)</sup>|² dm "
          "(Negrean, Kacso, Cristea 2015); generalized forces include gravity.</p>\n</body></html>\n";
  std::ofstream page(o.out + "/index.html");
  page << html.str();
  if (!page) {
    std::cerr << "appell report: cannot write " << o.out << "/index.html\n";
    return 2;  // a folder the user named that takes no file
  }
  std::cerr << "appell report: wrote " << o.out << "/index.html\n";
  return 0;
}

}  // namespace appell::app
