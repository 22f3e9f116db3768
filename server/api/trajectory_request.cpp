#include "api/trajectory_request.hpp"

#include <cmath>

#include "api/csv_table.hpp"
#include "api/json_fields.hpp"
#include "api/motion_design.hpp"
#include "api/ros_messages.hpp"
#include "trajectory/bspline.hpp"
#include "trajectory/hermite_segments.hpp"
#include "trajectory/polynomial.hpp"
#include "trajectory/simulation.hpp"
#include "trajectory/smoothing_spline.hpp"
#include "trajectory/spline.hpp"

namespace appell::api {

Eigen::VectorXd readTimes(const Eigen::VectorXd& times, const std::string& ptr, int minimum, int maximum) {
  if (times.size() < minimum || times.size() > maximum)
    invalidValue(ptr, "expected " + std::to_string(minimum) + ".." + std::to_string(maximum) + " times, got " +
                          std::to_string(times.size()));
  for (Eigen::Index i = 1; i < times.size(); ++i)
    if (!(times(i) > times(i - 1)))
      invalidValue(ptr + "/" + std::to_string(i), "times must increase strictly: " + json(times(i)).dump() + " s follows " +
                                                     json(times(i - 1)).dump() + " s");
  return times;
}

namespace {

constexpr int kMaxStateOrder = 7;  // q7: what energy order 6 reads
constexpr int kMaxEndOrder = 4;    // start_qdddd, goal_qdddd

// Boundary derivatives 1..orders of one end ("start" or "goal"): keys start_qd, start_qdd, …;
// missing = 0. Column k − 1 holds q^(k).
Eigen::MatrixXd readEndDerivatives(const json& t, const std::string& ptr, const std::string& end, int dof, int orders) {
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(dof, orders);
  for (int k = 1; k <= kMaxEndOrder; ++k) {
    const std::string key = end + "_" + derivativeKey(k);
    const json* v = member(t, ptr, key);
    if (v == nullptr) continue;
    if (k > orders)
      invalidValue(ptr + "/" + key, "this trajectory fixes derivatives up to order " + std::to_string(orders) + " at its ends");
    d.col(k - 1) = readVector(*v, ptr + "/" + key, dof);
  }
  return d;
}

// "at" (explicit times) or "samples" (a count of evenly spaced times, default 101).
Sampling readSampling(const json& t, const std::string& ptr, const TrajectoryLimits& limits) {
  Sampling sampling;
  if (const json* at = member(t, ptr, "at")) {
    if (member(t, ptr, "samples") != nullptr) invalidValue(ptr + "/at", "give either \"at\" or \"samples\", not both");
    const Eigen::VectorXd times = readVector(*at, ptr + "/at");
    if (times.size() < 1 || times.size() > limits.maxSamples)
      invalidValue(ptr + "/at", "expected 1.." + std::to_string(limits.maxSamples) + " times");
    for (Eigen::Index i = 1; i < times.size(); ++i)  // the summary's integrals run in time order
      if (times(i) < times(i - 1))
        invalidValue(ptr + "/at/" + std::to_string(i), "times must not decrease: " + json(times(i)).dump() + " s follows " +
                                                            json(times(i - 1)).dump() + " s (sort them)");
    sampling.at.assign(times.data(), times.data() + times.size());
    return sampling;
  }
  if (const json* s = member(t, ptr, "samples")) sampling.count = readInteger(*s, ptr + "/samples");
  if (sampling.count < 2 || sampling.count > limits.maxSamples)
    invalidValue(ptr + "/samples", "expected 2.." + std::to_string(limits.maxSamples) + ", got " + std::to_string(sampling.count));
  return sampling;
}

// The evaluation times of `sampling` over [start, end]; explicit times must lie within it.
std::vector<double> timesOver(const Sampling& sampling, double start, double end) {
  if (!sampling.at.empty()) {
    const double slack = 1e-9 * (end - start);
    for (std::size_t i = 0; i < sampling.at.size(); ++i)
      if (sampling.at[i] < start - slack || sampling.at[i] > end + slack)
        invalidValue("/trajectory/at/" + std::to_string(i), "time " + json(sampling.at[i]).dump() +
                                                                " s is outside the trajectory [" + json(start).dump() + ", " +
                                                                json(end).dump() + "] s");
    return sampling.at;
  }
  std::vector<double> time(sampling.count);
  for (int s = 0; s < sampling.count; ++s) time[s] = start + (end - start) * (static_cast<double>(s) / (sampling.count - 1));  // no overflow near DBL_MAX
  time.back() = end;
  return time;
}

// The motion sampled by the request's rule.
SampledTrajectory sampled(std::string type, std::shared_ptr<const trajectory::Trajectory> motion, Sampling sampling) {
  SampledTrajectory out{std::move(type), std::move(motion), {}, std::move(sampling), std::nullopt, nullptr, nullptr, std::nullopt, nullptr, nullptr};
  out.time = timesOver(out.sampling, out.motion->startTime(), out.motion->endTime());
  return out;
}

// An array of per-time joint vectors -> dof × count.
Eigen::MatrixXd readPositions(const json& value, const std::string& ptr, int dof, int count) {
  if (!value.is_array()) throw ApiError(400, "invalid_field", ptr, "expected an array of joint vectors");
  if (static_cast<int>(value.size()) != count)
    invalidValue(ptr, "expected " + std::to_string(count) + " joint vectors (one per time), got " + std::to_string(value.size()));
  Eigen::MatrixXd m(dof, count);
  for (int j = 0; j < count; ++j) m.col(j) = readVector(value[j], ptr + "/" + std::to_string(j), dof);
  return m;
}

SampledTrajectory readState(const json& t, const std::string& ptr, int dof) {
  expectKeys(t, ptr, {"type", "q", "qd", "qdd", "qddd", "qdddd", "q5", "q6", "q7"});
  Eigen::MatrixXd qk = Eigen::MatrixXd::Zero(dof, kMaxStateOrder + 1);
  qk.col(0) = readVector(required(t, ptr, "q"), ptr + "/q", dof);
  for (int k = 1; k <= kMaxStateOrder; ++k)
    if (const json* v = member(t, ptr, derivativeKey(k))) qk.col(k) = readVector(*v, ptr + "/" + derivativeKey(k), dof);
  return {"state", std::make_shared<trajectory::InstantState>(std::move(qk)), {0.0}, {}, std::nullopt, nullptr, nullptr, std::nullopt, nullptr, nullptr};
}

// `tuned`: duration tuning will choose the duration, so it may be left out (the search starts at 1 s).
SampledTrajectory readPolynomial(const json& t, const std::string& ptr, int dof, const TrajectoryLimits& limits, bool tuned) {
  expectKeys(t, ptr, {"type", "degree", "duration", "start", "goal", "start_qd", "start_qdd", "start_qddd", "start_qdddd",
                      "goal_qd", "goal_qdd", "goal_qddd", "goal_qdddd", "samples", "at", "optimize"});
  PolynomialSpec spec;
  spec.degree = readInteger(required(t, ptr, "degree"), ptr + "/degree");
  if (spec.degree != 5 && spec.degree != 7 && spec.degree != 9)
    invalidValue(ptr + "/degree", "expected 5, 7 or 9, got " + std::to_string(spec.degree));
  const json* durationField = tuned ? member(t, ptr, "duration") : &required(t, ptr, "duration");
  const double duration = durationField != nullptr ? readNumber(*durationField, ptr + "/duration") : 1.0;
  const int degree = spec.degree;
  if (!(duration > 0)) invalidValue(ptr + "/duration", "expected a number > 0 (s), got " + json(duration).dump());
  const int r = (spec.degree + 1) / 2;  // conditions per end: q and derivatives 1..r−1
  spec.start.resize(dof, r);
  spec.goal.resize(dof, r);
  spec.start.col(0) = readVector(required(t, ptr, "start"), ptr + "/start", dof);
  spec.goal.col(0) = readVector(required(t, ptr, "goal"), ptr + "/goal", dof);
  spec.start.rightCols(r - 1) = readEndDerivatives(t, ptr, "start", dof, r - 1);
  spec.goal.rightCols(r - 1) = readEndDerivatives(t, ptr, "goal", dof, r - 1);
  SampledTrajectory out{"polynomial", nullptr, {}, readSampling(t, ptr, limits), std::move(spec), nullptr, nullptr, std::nullopt, nullptr, nullptr};
  out = withDuration(out, duration);
  if (const json* optimize = member(t, ptr, "optimize"))  // the move fixes derivatives up to r − 1 at its ends
    out.optimize = readOptimize(*optimize, ptr + "/optimize", dof, r - 1, r - 1, {degree, {}}, {});
  return out;
}

// A trajectory's own message under the request's field, without its own "times: " prefix.
[[noreturn]] void invalidTimes(const std::string& field, const std::invalid_argument& e) {
  std::string message = e.what();
  if (message.rfind("times: ", 0) == 0) message.erase(0, 7);
  invalidValue(field, message);
}

SampledTrajectory readWaypoints(const json& t, const std::string& ptr, int dof, const TrajectoryLimits& limits) {
  expectKeys(t, ptr, {"type", "times", "positions", "start_qd", "start_qdd", "start_qddd", "start_qdddd", "goal_qd",
                      "goal_qdd", "goal_qddd", "goal_qdddd", "samples", "at", "optimize"});
  const Eigen::VectorXd times =
      readTimes(readVector(required(t, ptr, "times"), ptr + "/times"), ptr + "/times", 2, limits.maxWaypoints);
  const Eigen::MatrixXd positions = readPositions(required(t, ptr, "positions"), ptr + "/positions", dof, times.size());
  const Eigen::MatrixXd start = readEndDerivatives(t, ptr, "start", dof, kMaxEndOrder);
  const Eigen::MatrixXd goal = readEndDerivatives(t, ptr, "goal", dof, kMaxEndOrder);
  const Sampling sampling = readSampling(t, ptr, limits);
  SampledTrajectory out;
  try {
    out = sampled("waypoints", std::make_shared<trajectory::WaypointSpline>(times, positions, start, goal), sampling);
  } catch (const std::invalid_argument& e) {
    invalidTimes(ptr + "/times", e);
  }
  if (const json* optimize = member(t, ptr, "optimize")) {
    // Degree-9 pieces, C^8 at the inside waypoints, whose values the design keeps.
    trajectory::PiecewiseShape shape{9, {}};
    std::vector<double> vias;
    for (Eigen::Index i = 1; i + 1 < times.size(); ++i) {
      shape.breakpoints.push_back({times(i), 8});
      vias.push_back(times(i));
    }
    if (times(0) != 0) invalidValue(ptr + "/times", "an optimized move starts at t = 0: shift the times");
    out.optimize = readOptimize(*optimize, ptr + "/optimize", dof, kMaxEndOrder, kMaxEndOrder, std::move(shape), std::move(vias));
  }
  return out;
}

SampledTrajectory readBSpline(const json& t, const std::string& ptr, int dof, const TrajectoryLimits& limits) {
  expectKeys(t, ptr, {"type", "degree", "knots", "control_points", "samples", "at", "optimize"});
  const int degree = readInteger(required(t, ptr, "degree"), ptr + "/degree");
  if (degree < 5 || degree > 9) invalidValue(ptr + "/degree", "expected 5..9, got " + std::to_string(degree));
  const Eigen::VectorXd knots = readVector(required(t, ptr, "knots"), ptr + "/knots");
  const int count = static_cast<int>(knots.size()) - degree - 1;
  if (count < degree + 1 || count > limits.maxWaypoints)
    invalidValue(ptr + "/knots", "expected " + std::to_string(2 * degree + 2) + ".." + std::to_string(limits.maxWaypoints + degree + 1) +
                                     " knots (clamped: the first and last " + std::to_string(degree + 1) + " repeated), got " +
                                     std::to_string(knots.size()));
  if (knots(0) != 0) invalidValue(ptr + "/knots/0", "the first knot is the start time, 0 s; got " + json(knots(0)).dump());
  Eigen::MatrixXd points = readPositions(required(t, ptr, "control_points"), ptr + "/control_points", dof, count);
  std::shared_ptr<trajectory::BSpline> spline;
  try {
    spline = std::make_shared<trajectory::BSpline>(degree, std::vector<double>(knots.data(), knots.data() + knots.size()),
                                                   std::move(points));
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    invalidValue(ptr + (message.rfind("knots: ", 0) == 0 ? "/knots" : "/control_points"), message.substr(message.find(": ") + 2));
  }
  SampledTrajectory out = sampled("bspline", spline, readSampling(t, ptr, limits));
  if (const json* optimize = member(t, ptr, "optimize"))
    out.optimize = readOptimize(*optimize, ptr + "/optimize", dof, 2, std::min(4, degree - 1), {degree, spline->breakpoints()}, {});
  return out;
}

// The coordinates' joint types: a CSV's angle unit applies to the revolute ones, prismatic ones are in m.
std::vector<engine::JointType> coordinateTypes(const engine::Model& model) {
  std::vector<engine::JointType> types(model.dof);
  engine::toCoordinateOrder(model, model.jointType, types);
  return types;
}

// A joint the data do not move, held: a warning.
json heldJointWarning(const std::string& joint, double value, const std::string& source) {
  return {{"kind", "joint_held"}, {"joint", joint}, {"value", value},
          {"message", source + " does not give " + joint + ": it is held at " + json(value).dump()}};
}

// A CSV of samples needs two data rows at least.
void expectTwoRows(const CsvTable& table, const std::string& field) {
  if (table.rows.rows() < 2)
    invalidValue(field, "expected 2 or more data lines, got " + std::to_string(table.rows.rows()));
}

// A CSV's times without a unit are seconds, unless they cannot be: from 1e11 (3,000 years) they
// are a count of ms, us or ns since the epoch.
void expectSecondsOrUnit(const CsvUnits& units, double firstTime, const std::string& ptr) {
  if (!units.timeGiven && std::abs(firstTime) >= 1e11)
    invalidValue(ptr + "/units", "the CSV's times start at " + json(firstTime).dump() +
                                     ", too large for seconds: give their unit, \"units\": {\"time\": \"ns\"} (or \"us\", \"ms\")");
}

// The model coordinate a CSV column's name gives, -1 if none: a joint's name as it is, else with
// a unit after it ("elbow_joint [rad]"), or PlotJuggler's "/joint_states/elbow_joint/position".
int coordinateOfColumnName(const std::string& column, const std::vector<std::string>& names) {
  if (const auto exact = std::find(names.begin(), names.end(), column); exact != names.end()) return static_cast<int>(exact - names.begin());
  const std::string base = csvSplitUnit(column).name;
  for (std::size_t u = 0; u < names.size(); ++u)
    if (base == names[u] || column.ends_with("/" + names[u] + "/position")) return static_cast<int>(u);
  return -1;
}

// A CSV of samples: "columns": {"time": NAME, "joints": {joint: NAME, …}}; without it the
// header's columns named like the model's joints (coordinateOfColumnName); without a header
// naming a joint, the time then one column per joint in the model's order (a
// `columns_by_position` warning where a header names them otherwise). The time: "columns"'
// time, else the column its name says is (csvTimeNameRank) and no joint's, else the first.
// "units": {"time", "angle"}, else the units the columns' names state, else s and rad. Times
// relative to the first row, to the digits given (its time in timeOffset).
void readCsvSamples(const CsvTable& table, const json& t, const std::string& ptr, const engine::Model& model,
                    Eigen::VectorXd& times, Eigen::MatrixXd& values, double& timeOffset, json& warnings) {
  const std::string field = ptr + "/csv";
  CsvUnits units = readCsvUnits(member(t, ptr, "units"), ptr + "/units", true);
  const std::vector<std::string> names = engine::coordinateNames(model);
  const std::vector<engine::JointType> types = coordinateTypes(model);
  const int dof = model.dof, columnCount = static_cast<int>(table.rows.cols()), headerCount = static_cast<int>(table.header.size());
  int timeColumn = -1;
  std::vector<int> jointColumns(dof, -1);
  const auto header = [&](int c) { return c < headerCount ? table.header[c] : std::string(); };
  const json* columns = member(t, ptr, "columns");
  if (columns != nullptr) {
    const std::string at = ptr + "/columns";
    expectKeys(expectObject(*columns, at), at, {"time", "joints"});
    if (const json* time = member(*columns, at, "time")) timeColumn = csvColumn(table, readString(*time, at + "/time"), at + "/time");
    const json& joints = expectObject(required(*columns, at, "joints"), at + "/joints");
    for (const auto& [joint, column] : joints.items()) {
      const std::string jointAt = at + "/joints/" + pointerToken(joint);
      const auto found = std::find(names.begin(), names.end(), joint);
      if (found == names.end()) invalidValue(jointAt, "the model has no joint \"" + joint + "\"");
      jointColumns[found - names.begin()] = csvColumn(table, readString(column, jointAt), jointAt);
    }
  } else {
    for (int c = 0; c < headerCount; ++c) {
      const int u = coordinateOfColumnName(table.header[c], names);
      if (u < 0) continue;
      if (jointColumns[u] >= 0) csvNamedTwice(names[u], jointColumns[u], c, field);
      jointColumns[u] = c;
    }
  }
  const auto isJointColumn = [&](int c) { return std::find(jointColumns.begin(), jointColumns.end(), c) != jointColumns.end(); };
  if (timeColumn < 0) {  // the column named as the time, not a joint's
    int bestRank = -1;
    for (int c = 0; c < headerCount; ++c)
      if (const int rank = csvTimeNameRank(table.header[c]); rank >= 0 && !isJointColumn(c) && (bestRank < 0 || rank < bestRank))
        timeColumn = c, bestRank = rank;
  }
  const bool named = columns != nullptr || std::any_of(jointColumns.begin(), jointColumns.end(), [](int c) { return c >= 0; }) ||
                     std::any_of(table.header.begin(), table.header.end(), [&](const std::string& h) {
                       return std::find(model.jointNames.begin(), model.jointNames.end(), h) != model.jointNames.end();
                     });
  if (!named) {  // the time (the column named so, else the first), then one column per joint in order
    if (columnCount != dof + 1)
      invalidValue(field, "expected " + std::to_string(dof + 1) + " columns (time, then one per joint), got " +
                              std::to_string(columnCount) + "; name them with \"columns\"");
    if (timeColumn < 0) timeColumn = 0;
    for (int c = 0, u = 0; c < columnCount; ++c)
      if (c != timeColumn) jointColumns[u++] = c;
    if (!table.header.empty()) {  // a header that names no joint: say how its columns were taken
      std::string pairs;
      for (int u = 0; u < dof; ++u) pairs += (u ? ", " : "") + table.header[jointColumns[u]] + " as " + names[u];
      warnings.push_back({{"kind", "columns_by_position"},
                          {"message", "the CSV's header names no joint of the model, so its columns are read in the model's order: " +
                                          table.header[timeColumn] + " as the time, " + pairs}});
    }
  }
  if (timeColumn < 0) {  // the first column, unless it is a joint's
    for (int u = 0; u < dof; ++u)
      if (jointColumns[u] == 0)
        invalidValue(columns != nullptr ? ptr + "/columns/time" : field,
                     "no column is the time: the first, \"" + header(0) + "\", is " + names[u] +
                         "'s; name the time's column time, timestamp, t or stamp (a unit may follow: time_ms, \"time [s]\"), "
                         "or give \"columns\": {\"time\": …}");
    timeColumn = 0;
  }
  expectTwoRows(table, field);
  double stated = csvTimeUnitOfName(header(timeColumn));
  const Eigen::ArrayXd timeCells = table.rows.col(timeColumn).array();
  if (stated == 1e-9 && csvSplitUnit(header(timeColumn)).unit.empty() && (timeCells != timeCells.round()).any())
    stated = 0;  // rostopic's %time and header stamps are whole nanoseconds: with fractions, another tool's seconds
  if (!units.timeGiven && stated > 0) units.time = stated, units.timeGiven = true;
  const Eigen::VectorXd sinceFirst = csvColumnSinceFirst(table, timeColumn, field);  // every value checked finite
  const double first = table.rows(0, timeColumn);
  expectSecondsOrUnit(units, first, ptr);
  times = readTimes(units.time * sinceFirst, field, 2, static_cast<int>(table.rows.rows()) + 1);
  timeOffset = units.time * first;
  const double meanInterval = times(times.size() - 1) / static_cast<double>(times.size() - 1);
  // a logger's rows, not a few waypoints; or rows 10 s or more apart, which an arm's waypoints seldom are (20 ms read as 20 s)
  if (!units.timeGiven && ((meanInterval >= 1 && times.size() >= 20) || meanInterval >= 10))
    warnings.push_back({{"kind", "time_unit_assumed"},
                        {"message", "the CSV's times are read as seconds, its rows " + json(meanInterval).dump() +
                                        " s apart on average; if they are in ms, us or ns, give \"units\": {\"time\": …}"}});
  values = Eigen::MatrixXd::Zero(dof, times.size());
  int held = 0;
  for (int u = 0; u < dof; ++u) {
    if (jointColumns[u] < 0) {
      warnings.push_back(heldJointWarning(names[u], 0, "the CSV"));
      ++held;
      continue;
    }
    double scale = 1;
    if (types[u] == engine::JointType::kRevolute) {  // the angle's unit: "units", else the one the column's name states
      const std::string_view stated = csvSplitUnit(header(jointColumns[u])).unit;
      const bool degrees = stated == "deg";
      if (units.angleGiven && (stated == "deg" || stated == "rad") && (units.angle != 1) != degrees)
        invalidValue(ptr + "/units/angle", "the CSV's column \"" + header(jointColumns[u]) + "\" states " + std::string(stated) +
                                               ", \"units\" another: give the one the file has, or leave \"angle\" out");
      scale = units.angleGiven ? units.angle : degrees ? M_PI / 180 : 1.0;
    }
    values.row(u) = scale * csvFiniteColumn(table, jointColumns[u], field).transpose();
  }
  if (held == dof)
    invalidValue(ptr + "/columns", "no column names a joint of the model: give \"columns\": {\"time\": …, \"joints\": {joint: column, …}}");
}

SampledTrajectory readSamples(const json& t, const std::string& ptr, const engine::Model& model, const TrajectoryLimits& limits) {
  expectKeys(t, ptr, {"type", "times", "positions", "csv", "columns", "units", "joint_states", "yaml", "degree", "smoothing",
                      "samples", "at"});
  const int dof = model.dof;
  Eigen::VectorXd times;
  Eigen::MatrixXd values;
  std::string timesField = ptr + "/times";
  json warnings = json::array(), source = json::object();
  const int sources = (t.contains("csv") ? 1 : 0) + (t.contains("times") || t.contains("positions") ? 1 : 0) +
                      (t.contains("joint_states") ? 1 : 0) + (t.contains("yaml") ? 1 : 0);
  if (sources != 1) invalidValue(ptr, "give one of \"times\" with \"positions\", \"csv\", \"joint_states\" or \"yaml\" (JointState messages)");
  for (const char* key : {"columns", "units"})
    if (t.contains(key) && !t.contains("csv")) invalidValue(ptr + "/" + key, "applies to \"csv\" only");
  if (const json* csv = member(t, ptr, "csv")) {
    timesField = ptr + "/csv";
    const std::string& text = readString(*csv, timesField);
    const CsvTable table = readCsvTable(text, timesField, -1, "time, then one per joint", limits.maxSamples);
    double offset = 0;
    readCsvSamples(table, t, ptr, model, times, values, offset, warnings);
    source["time_offset"] = offset;
  } else if (t.contains("joint_states") || t.contains("yaml")) {
    json messages;
    if (const json* yaml = member(t, ptr, "yaml")) {
      timesField = ptr + "/yaml";
      for (json& document : yamlDocuments(readString(*yaml, timesField), timesField)) messages.push_back(std::move(document));
    } else {
      timesField = ptr + "/joint_states";
      messages = t["joint_states"];
    }
    const JointStateSamples states = readJointStates(messages, timesField, model, limits.maxSamples);
    times = states.times;
    values = states.positions;
    for (const std::string& joint : states.missing) warnings.push_back(heldJointWarning(joint, 0, "the JointState messages"));
    for (json& w : mimicMismatchWarnings(states.mimicMismatches, "the JointState messages")) warnings.push_back(std::move(w));
    for (json& w : namedJointWarnings(states.fromMimic, states.notMoving, model, "the JointState messages")) warnings.push_back(std::move(w));
    for (const std::string& joint : states.ignored)
      warnings.push_back({{"kind", "joint_ignored"}, {"joint", joint},
                          {"message", "the model has no joint " + joint + ": the JointState messages' values of it are left out"}});
    // The recorder's timing: the spread of the stamps' intervals.
    const Eigen::ArrayXd intervals = (times.tail(times.size() - 1) - times.head(times.size() - 1)).array();
    const double mean = intervals.mean();
    source = {{"time_offset", states.timeOffset},
              {"messages_skipped", states.skipped},
              {"stamps", {{"mean_interval", mean},
                          {"interval_spread", std::sqrt((intervals - mean).square().mean())},
                          {"min_interval", intervals.minCoeff()},
                          {"max_interval", intervals.maxCoeff()}}}};
  } else {
    times = readTimes(readVector(required(t, ptr, "times"), timesField), timesField, 2, limits.maxSamples);
    values = readPositions(required(t, ptr, "positions"), ptr + "/positions", dof, times.size());
  }
  trajectory::SmoothingOptions options;
  if (const json* d = member(t, ptr, "degree")) {
    options.degree = readInteger(*d, ptr + "/degree");
    if (options.degree != 5 && options.degree != 7 && options.degree != 9)
      invalidValue(ptr + "/degree", "expected 5, 7 or 9, got " + std::to_string(options.degree));
  }
  if (const json* s = member(t, ptr, "smoothing")) {
    options.smoothing = readNumber(*s, ptr + "/smoothing");
    if (options.smoothing < 0) invalidValue(ptr + "/smoothing", "expected >= 0 (a time scale in mean sample spacings); omit it to choose by cross-validation");
  }
  std::shared_ptr<trajectory::SmoothingSpline> spline;
  try {
    spline = std::make_shared<trajectory::SmoothingSpline>(times, values, options);
  } catch (const std::invalid_argument& e) {
    invalidTimes(timesField, e);
  }
  const Eigen::VectorXd rms = spline->residualRms(), smoothing = spline->smoothing();
  SampledTrajectory out = sampled("samples", spline, readSampling(t, ptr, limits));
  out.fit = {{"residual_rms", std::vector<double>(rms.data(), rms.data() + rms.size())},
             {"smoothing", std::vector<double>(smoothing.data(), smoothing.data() + smoothing.size())},
             {"degree", spline->degree()},
             {"samples", times.size()}};
  out.fit.update(source);
  out.warnings = std::move(warnings);
  return out;
}

// The points where the controller's interpolation jumps: at each inside point, the lowest
// derivative that differs between the segments on its two sides (beyond rounding: 1e-9 of the
// largest value of that derivative at the point), the joint where it differs most, and by how much.
json controllerJumps(const trajectory::HermiteSegments& motion, const std::vector<std::string>& names) {
  json points = json::array();
  const std::vector<double>& times = motion.times();
  for (int i = 1; i < motion.segments(); ++i) {
    const Eigen::MatrixXd left = motion.segmentDerivatives(i - 1, times[i], motion.degree()),
                          right = motion.segmentDerivatives(i, times[i], motion.degree());
    for (int k = 1; k <= motion.degree(); ++k) {
      Eigen::Index joint = 0;
      const double size = (right.col(k) - left.col(k)).cwiseAbs().maxCoeff(&joint);
      const double scale = std::max(left.col(k).cwiseAbs().maxCoeff(), right.col(k).cwiseAbs().maxCoeff());
      if (!(size > 1e-9 * scale)) continue;
      points.push_back({{"time", times[i]}, {"order", k}, {"joint", names[joint]}, {"size", right(joint, k) - left(joint, k)}});
      break;
    }
  }
  return {{"count", points.size()}, {"points", std::move(points)}};
}

// "joint_trajectory": a JointTrajectory, RobotTrajectory or DisplayTrajectory ("message" as JSON or
// "yaml"), played as the joint_trajectory_controller does ("interpolation": "controller"), or
// through a smoothing spline ("smooth") or the waypoint spline ("spline"). A first point after
// t = 0 is reached from the start state (DisplayTrajectory's trajectory_start, else the first point).
SampledTrajectory readJointTrajectory(const json& t, const std::string& ptr, const engine::Model& model, const TrajectoryLimits& limits) {
  expectKeys(t, ptr, {"type", "message", "yaml", "interpolation", "samples", "at"});
  if (t.contains("message") == t.contains("yaml"))
    invalidValue(ptr, "give the message as \"message\" (JSON) or as \"yaml\" (as `ros2 topic echo` prints it), one of them");
  json message;
  std::string field = ptr + "/message";
  std::size_t documents = 1;
  if (const json* yaml = member(t, ptr, "yaml")) {
    field = ptr + "/yaml";
    std::vector<json> all = yamlDocuments(readString(*yaml, field), field);
    documents = all.size();
    message = std::move(all.front());
  } else {
    message = t["message"];
  }
  std::string interpolation = "controller";
  if (const json* i = member(t, ptr, "interpolation")) {
    interpolation = readString(*i, ptr + "/interpolation");
    if (interpolation != "controller" && interpolation != "smooth" && interpolation != "spline")
      invalidValue(ptr + "/interpolation", "expected \"controller\", \"smooth\" or \"spline\", got \"" + interpolation + "\"");
  }
  JointTrajectoryPoints p = readJointTrajectoryMessage(message, field, model, limits.maxWaypoints);
  const Eigen::Index given = p.times.size();
  const double firstTime = p.times(0);
  if (firstTime > 0) {  // from the start state at t = 0, at rest
    const auto prepend = [](Eigen::MatrixXd& m, const Eigen::VectorXd& column) {
      if (m.size() == 0) return;
      Eigen::MatrixXd out(m.rows(), m.cols() + 1);
      out << column, m;
      m = std::move(out);
    };
    Eigen::VectorXd start = p.positions.col(0);
    if (p.hasStart) start = p.start;
    prepend(p.positions, start);
    prepend(p.velocities, Eigen::VectorXd::Zero(model.dof));
    prepend(p.accelerations, Eigen::VectorXd::Zero(model.dof));
    p.fields.insert(p.fields.begin(), p.fields.front());  // the start at rest gives what the first point gives
    Eigen::VectorXd times(p.times.size() + 1);
    times << 0, p.times;
    p.times = std::move(times);
  }
  if (p.times.size() < 2) invalidValue(field, "one point at t = 0 is no motion: give two points, or a first point after t = 0");
  const std::vector<std::string> names = engine::coordinateNames(model);
  std::shared_ptr<const trajectory::Trajectory> motion;
  json summary = nullptr;
  json fit = {{"interpolation", interpolation}, {"points", given}};
  try {
    if (interpolation == "controller") {
      const auto segments = std::make_shared<trajectory::HermiteSegments>(p.times, p.positions, p.velocities, p.accelerations, p.fields);
      json counts = {{"linear", 0}, {"cubic", 0}, {"quintic", 0}};
      for (int i = 0; i < segments->segments(); ++i) {
        const int d = segments->segmentDegree(i);
        counts[d == 1 ? "linear" : d == 3 ? "cubic" : "quintic"] = counts[d == 1 ? "linear" : d == 3 ? "cubic" : "quintic"].get<int>() + 1;
      }
      fit["segments"] = std::move(counts);
      summary = {{"jumps", controllerJumps(*segments, names)}};
      motion = segments;
    } else if (interpolation == "spline") {
      // The end derivatives the end points give (velocities, accelerations), zero otherwise.
      const Eigen::Index last = p.times.size() - 1;
      Eigen::MatrixXd start(model.dof, 2), end(model.dof, 2);
      start << p.velocities.col(0), p.accelerations.col(0);
      end << p.velocities.col(last), p.accelerations.col(last);
      motion = std::make_shared<trajectory::WaypointSpline>(p.times, p.positions, start, end);
    } else {
      const auto spline = std::make_shared<trajectory::SmoothingSpline>(p.times, p.positions, trajectory::SmoothingOptions{});
      const Eigen::VectorXd rms = spline->residualRms();
      fit["residual_rms"] = std::vector<double>(rms.data(), rms.data() + rms.size());
      motion = spline;
    }
  } catch (const std::invalid_argument& e) {
    invalidTimes(field + "/points", e);
  }
  SampledTrajectory out = sampled("joint_trajectory", motion, readSampling(t, ptr, limits));
  out.fit = std::move(fit);
  out.summary = std::move(summary);
  out.warnings = json::array();
  for (const std::string& joint : p.missing) {
    const auto at = std::find(names.begin(), names.end(), joint) - names.begin();
    out.warnings.push_back(heldJointWarning(joint, p.start(at), "the trajectory message"));
  }
  for (const std::string& joint : p.ignored)
    out.warnings.push_back({{"kind", "joint_ignored"}, {"joint", joint},
                            {"message", "the model has no joint " + joint + " (in the start state): it is left out"}});
  if (firstTime > 0 && !p.hasStart)
    out.warnings.push_back({{"kind", "start_assumed"},
                            {"message", "the first point is at " + json(firstTime).dump() +
                                            " s and no start state is given: the motion starts at rest at the first point's "
                                            "positions (a controller starts from the robot's state; give it as a "
                                            "DisplayTrajectory's trajectory_start)"}});
  if (interpolation == "spline" && std::any_of(p.fields.begin() + 1, p.fields.end() - 1, [](int f) { return f > 1; }))
    out.warnings.push_back({{"kind", "derivatives_ignored"},
                            {"message", "the spline interpolation passes through the points' positions: their velocities "
                                        "and accelerations are used at the ends only (\"controller\" follows them all)"}});
  for (json& w : mimicMismatchWarnings(p.mimicMismatches, "the trajectory message")) out.warnings.push_back(std::move(w));
  for (json& w : namedJointWarnings(p.fromMimic, p.notMoving, model, "the trajectory message")) out.warnings.push_back(std::move(w));
  if (p.startDifference > 1e-6)  // a controller starts from the robot's state: the plan's first point should be it
    out.warnings.push_back({{"kind", "start_differs"},
                            {"joint", p.startDifferenceJoint},
                            {"difference", p.startDifference},
                            {"message", "the first point, at t = 0, differs from the DisplayTrajectory's trajectory_start by up to " +
                                            json(p.startDifference).dump() + " (" + p.startDifferenceJoint +
                                            "): the motion starts at the point"}});
  if (p.multiDofIgnored)
    out.warnings.push_back({{"kind", "multi_dof_ignored"},
                            {"message", "the RobotTrajectory's multi_dof_joint_trajectory is not analysed: its motion is "
                                        "not in the model's joints"}});
  if (p.trajectories > 1 || documents > 1)
    out.warnings.push_back({{"kind", "messages_ignored"},
                            {"message", p.trajectories > 1 ? "the DisplayTrajectory holds " + std::to_string(p.trajectories) +
                                                                 " trajectories: the first is analysed"
                                                           : "the YAML holds " + std::to_string(documents) + " messages: the first is analysed"}});
  return out;
}

// The law that drives a simulation: {"constant": [...]}, {"polynomial": [[c0, c1, …] per
// joint]} (in t, s) or {"times": [...], "values": [[…] per time]}, covering [0, duration].
std::shared_ptr<const trajectory::Trajectory> readLaw(const json& value, const std::string& ptr, int dof, double duration,
                                                     const TrajectoryLimits& limits) {
  constexpr int kMaxLawDegree = 20;
  const json& law = expectKeys(expectObject(value, ptr), ptr, {"constant", "polynomial", "times", "values"});
  const int given = (law.contains("constant") ? 1 : 0) + (law.contains("polynomial") ? 1 : 0) + (law.contains("times") ? 1 : 0);
  if (given != 1) invalidValue(ptr, "expected one of {\"constant\": […]}, {\"polynomial\": [[c0, c1, …], …]} or {\"times\": […], \"values\": […]}");
  if (const json* constant = member(law, ptr, "constant"))
    return std::make_shared<trajectory::TimePolynomial>(Eigen::MatrixXd(readVector(*constant, ptr + "/constant", dof)));
  if (const json* polynomial = member(law, ptr, "polynomial")) {
    const std::string field = ptr + "/polynomial";
    if (!polynomial->is_array() || static_cast<int>(polynomial->size()) != dof)
      invalidValue(field, "expected " + std::to_string(dof) + " coefficient arrays [c0, c1, …] (one per joint)");
    std::vector<Eigen::VectorXd> rows;
    int terms = 1;
    for (int c = 0; c < dof; ++c) {
      rows.push_back(readVector((*polynomial)[c], field + "/" + std::to_string(c)));
      if (rows.back().size() < 1 || rows.back().size() > kMaxLawDegree + 1)
        invalidValue(field + "/" + std::to_string(c), "expected 1.." + std::to_string(kMaxLawDegree + 1) + " coefficients");
      terms = std::max<int>(terms, static_cast<int>(rows.back().size()));
    }
    Eigen::MatrixXd coefficients = Eigen::MatrixXd::Zero(dof, terms);
    for (int c = 0; c < dof; ++c) coefficients.row(c).head(rows[c].size()) = rows[c].transpose();
    return std::make_shared<trajectory::TimePolynomial>(std::move(coefficients));
  }
  const Eigen::VectorXd times = readTimes(readVector(required(law, ptr, "times"), ptr + "/times"), ptr + "/times", 2, limits.maxWaypoints);
  if (times(0) > 0 || times(times.size() - 1) < duration)
    invalidValue(ptr + "/times", "the law's times [" + json(times(0)).dump() + ", " + json(times(times.size() - 1)).dump() +
                                     "] s must cover the simulation's [0, " + json(duration).dump() + "] s");
  const Eigen::MatrixXd values = readPositions(required(law, ptr, "values"), ptr + "/values", dof, times.size());
  try {
    return trajectory::interpolatingLaw(times, values);
  } catch (const std::invalid_argument& e) {
    invalidTimes(ptr + "/times", e);
  }
}

// The keys of a simulation's law, by order: d^(p−1)τ/dt^(p−1).
constexpr const char* kLawKeys[] = {"generalized_force", "generalized_force_rate", "generalized_force_rate2"};

constexpr double kEnergyResidualWarned = 1e-2;  // of the energy scale

SampledTrajectory readSimulation(const json& t, const std::string& ptr, const engine::Model& model,
                                 const TrajectoryLimits& limits, int derivatives) {
  expectKeys(t, ptr, {"type", "order", "duration", "samples", "at", "initial", "generalized_force", "generalized_force_rate",
                      "generalized_force_rate2", "tolerance"});
  const int dof = model.dof;
  trajectory::SimulationSpec spec;
  spec.order = readInteger(required(t, ptr, "order"), ptr + "/order");
  const int p = spec.order;
  if (p < 1 || p > 3) invalidValue(ptr + "/order", "expected 1, 2 or 3, got " + std::to_string(p));
  spec.duration = readNumber(required(t, ptr, "duration"), ptr + "/duration");
  if (!(spec.duration > 0)) invalidValue(ptr + "/duration", "expected a number > 0 (s), got " + json(spec.duration).dump());
  if (const json* tolerance = member(t, ptr, "tolerance")) {
    spec.tolerance = readNumber(*tolerance, ptr + "/tolerance");
    if (!(spec.tolerance >= 1e-14 && spec.tolerance <= 0.1))
      invalidValue(ptr + "/tolerance", "expected 1e-14..0.1 (the error allowed per step, absolute and relative), got " +
                                           json(spec.tolerance).dump());
  }
  // initial: q, qd, then qdd (order ≥ 2) and qddd (order 3), all required.
  const std::string initialPtr = ptr + "/initial";
  const json& initial = expectObject(required(t, ptr, "initial"), initialPtr);
  expectKeys(initial, initialPtr, {"q", "qd", "qdd", "qddd"});
  for (const auto& [key, value] : initial.items()) {
    int k = 0;
    while (derivativeKey(k) != key) ++k;
    if (k > p)
      invalidValue(initialPtr + "/" + key, "an order-" + std::to_string(p) + " simulation starts from " +
                                               (p == 1 ? "q and qd" : "q, qd and qdd") + " only");
  }
  spec.initial.resize(dof, p + 1);
  for (int k = 0; k <= p; ++k) {
    const json* v = member(initial, initialPtr, derivativeKey(k));
    if (v == nullptr)
      invalidValue(initialPtr + "/" + derivativeKey(k), "required: an order-" + std::to_string(p) + " simulation starts from " +
                                                            (p == 1 ? "q and qd" : p == 2 ? "q, qd and qdd" : "q, qd, qdd and qddd"));
    spec.initial.col(k) = readVector(*v, initialPtr + "/" + derivativeKey(k), dof);
  }
  // The law of d^(p−1)τ/dt^(p−1); order 1 may leave it out (τ = 0).
  for (int order = 1; order <= 3; ++order) {
    const json* law = member(t, ptr, kLawKeys[order - 1]);
    if (law == nullptr) continue;
    if (order != p)
      invalidValue(ptr + "/" + kLawKeys[order - 1], "an order-" + std::to_string(p) + " simulation is driven by \"" +
                                                        kLawKeys[p - 1] + "\"");
    spec.law = readLaw(*law, ptr + "/" + kLawKeys[p - 1], dof, spec.duration, limits);
  }
  if (!spec.law && p > 1)
    invalidValue(ptr + "/" + kLawKeys[p - 1], "required for an order-" + std::to_string(p) + " simulation");
  // Work per step grows with the robot (a Cholesky solve of M per evaluation): fewer steps for large ones.
  spec.maxSteps = std::max(2'000, 100'000 * 10 / std::max(10, model.nq));

  Sampling sampling = readSampling(t, ptr, limits);
  const std::vector<double> times = timesOver(sampling, 0, spec.duration);
  std::shared_ptr<const trajectory::SimulatedMotion> motion;
  try {
    motion = std::make_shared<trajectory::SimulatedMotion>(model, spec, times, derivatives);
  } catch (const trajectory::SimulationError& e) {
    const std::vector<std::string> names = engine::coordinateNames(model);
    const std::string joint = e.coordinate >= 0 ? " (joint " + names[e.coordinate] + ")" : "";
    throw ApiError(422, "simulation_failed", ptr, std::string(e.what()) + joint);
  }
  SampledTrajectory out{"simulation", motion, times, std::move(sampling), std::nullopt, nullptr, nullptr, std::nullopt, nullptr, nullptr};
  const trajectory::SimulationReport& report = motion->report();
  json events = json::array();
  for (const trajectory::LimitEvent& event : report.events)
    events.push_back({{"joint", model.jointNames[event.joint]}, {"kind", event.kind}, {"time", event.time}, {"limit", event.limit}});
  out.simulation = {{"order", p},
                    {"tolerance", spec.tolerance},
                    {"steps", report.steps},
                    {"rejected_steps", report.rejected},
                    {"worst_error", report.worstError},
                    {"energy_balance_residual", report.energyResidual},
                    {"energy_scale", report.energyScale},
                    {"limit_events", std::move(events)}};
  const auto vector = [](const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  if (p >= 2) out.simulation["initial_generalized_force"] = vector(report.initialForce[0]);
  if (p >= 3) out.simulation["initial_generalized_force_rate"] = vector(report.initialForce[1]);
  // Energy in = energy gained, to the tolerance: a residual of a percent of the energies is a
  // motion the integration no longer follows (an order-3 run near a singular mass matrix).
  if (report.energyResidual > kEnergyResidualWarned * report.energyScale) {
    json warning = {{"kind", "energy_not_conserved"}, {"residual", report.energyResidual}, {"scale", report.energyScale}};
    warning["message"] = "the work of the forces and the energy gained differ by " + json(report.energyResidual).dump() +
                         " J of " + json(report.energyScale).dump() +
                         " J: the integration has drifted from the motion; tighten \"tolerance\", or take a lower order";
    out.warnings = json::array({std::move(warning)});
  }
  return out;
}

}  // namespace

std::string derivativeKey(int k) {
  static const char* const kKeys[] = {"q", "qd", "qdd", "qddd", "qdddd"};
  if (k < 5) return kKeys[k];
  std::string key = std::to_string(k);  // not "q" + …: GCC 12 warns falsely there (-Wrestrict, PR 105329)
  key.insert(key.begin(), 'q');
  return key;
}

SampledTrajectory readTrajectory(const json& request, const engine::Model& model, const TrajectoryLimits& limits,
                                 int derivatives) {
  const int dof = model.dof;
  const std::string ptr = "/trajectory";
  const json& t = expectObject(required(request, "", "trajectory"), ptr);
  const std::string& type = readString(required(t, ptr, "type"), ptr + "/type");
  if (type == "state") return readState(t, ptr, dof);
  if (type == "polynomial") return readPolynomial(t, ptr, dof, limits, request.contains("tune_duration"));
  if (type == "waypoints") return readWaypoints(t, ptr, dof, limits);
  if (type == "bspline") return readBSpline(t, ptr, dof, limits);
  if (type == "samples") return readSamples(t, ptr, model, limits);
  if (type == "joint_trajectory") return readJointTrajectory(t, ptr, model, limits);
  if (type == "simulation") return readSimulation(t, ptr, model, limits, derivatives);
  invalidValue(ptr + "/type", "expected \"state\", \"polynomial\", \"waypoints\", \"bspline\", \"samples\", \"joint_trajectory\" "
                              "or \"simulation\", got \"" + type + "\"");
}

SampledTrajectory withDuration(const SampledTrajectory& trajectory, double duration) {
  const PolynomialSpec& spec = trajectory.polynomial.value();
  SampledTrajectory out = sampled(
      "polynomial", std::make_shared<trajectory::PolynomialMove>(spec.degree, duration, spec.start, spec.goal),
      trajectory.sampling);
  out.polynomial = spec;
  return out;
}

}  // namespace appell::api
