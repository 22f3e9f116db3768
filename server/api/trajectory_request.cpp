#include "api/trajectory_request.hpp"

#include <cmath>
#include <memory>
#include <sstream>

#include "api/json_fields.hpp"
#include "trajectory/polynomial.hpp"
#include "trajectory/smoothing_spline.hpp"
#include "trajectory/spline.hpp"

namespace appell::api {
namespace {

// Boundary derivatives 1..orders of one end ("start" or "goal"): keys start_qd, start_qdd, …;
// missing = 0. Column k − 1 holds q^(k).
Eigen::MatrixXd readEndDerivatives(const json& t, const std::string& ptr, const std::string& end, int nq, int orders) {
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(nq, orders);
  for (int k = 1; k <= 4; ++k) {
    const std::string key = end + "_" + derivativeKey(k);
    const json* v = member(t, ptr, key);
    if (v == nullptr) continue;
    if (k > orders)
      invalidValue(ptr + "/" + key, "this trajectory fixes derivatives up to order " + std::to_string(orders) + " at its ends");
    d.col(k - 1) = readVector(*v, ptr + "/" + key, nq);
  }
  return d;
}

// Evaluation times: "at" (explicit, within [start, end]) or "samples" uniform points (default 101).
std::vector<double> readEvaluationTimes(const json& t, const std::string& ptr, double start, double end,
                                        const TrajectoryLimits& limits) {
  if (const json* at = member(t, ptr, "at")) {
    if (member(t, ptr, "samples") != nullptr) invalidValue(ptr + "/at", "give either \"at\" or \"samples\", not both");
    const Eigen::VectorXd times = readVector(*at, ptr + "/at");
    if (times.size() < 1 || times.size() > limits.maxSamples)
      invalidValue(ptr + "/at", "expected 1.." + std::to_string(limits.maxSamples) + " times");
    const double slack = 1e-9 * (end - start);
    for (Eigen::Index i = 0; i < times.size(); ++i)
      if (times(i) < start - slack || times(i) > end + slack)
        invalidValue(ptr + "/at/" + std::to_string(i), "time " + json(times(i)).dump() + " s is outside the trajectory [" +
                                                         json(start).dump() + ", " + json(end).dump() + "] s");
    return {times.data(), times.data() + times.size()};
  }
  int count = 101;
  if (const json* s = member(t, ptr, "samples")) count = readInteger(*s, ptr + "/samples");
  if (count < 2 || count > limits.maxSamples)
    invalidValue(ptr + "/samples", "expected 2.." + std::to_string(limits.maxSamples) + ", got " + std::to_string(count));
  std::vector<double> time(count);
  for (int s = 0; s < count; ++s) time[s] = start + (end - start) * s / (count - 1);
  time.back() = end;
  return time;
}

// Strictly increasing finite times.
Eigen::VectorXd readTimes(const json& value, const std::string& ptr, int minimum, int maximum) {
  const Eigen::VectorXd times = readVector(value, ptr);
  if (times.size() < minimum || times.size() > maximum)
    invalidValue(ptr, "expected " + std::to_string(minimum) + ".." + std::to_string(maximum) + " times, got " +
                          std::to_string(times.size()));
  for (Eigen::Index i = 1; i < times.size(); ++i)
    if (!(times(i) > times(i - 1)))
      invalidValue(ptr + "/" + std::to_string(i), "times must increase strictly: " + json(times(i)).dump() + " s follows " +
                                                     json(times(i - 1)).dump() + " s");
  return times;
}

// An array of per-time joint vectors -> nq × count.
Eigen::MatrixXd readPositions(const json& value, const std::string& ptr, int nq, int count) {
  if (!value.is_array()) throw ApiError(400, "invalid_field", ptr, "expected an array of joint vectors");
  if (static_cast<int>(value.size()) != count)
    invalidValue(ptr, "expected " + std::to_string(count) + " joint vectors (one per time), got " + std::to_string(value.size()));
  Eigen::MatrixXd m(nq, count);
  for (int j = 0; j < count; ++j) m.col(j) = readVector(value[j], ptr + "/" + std::to_string(j), nq);
  return m;
}

SampledTrajectory readState(const json& t, const std::string& ptr, int nq, int order) {
  Eigen::MatrixXd qk = Eigen::MatrixXd::Zero(nq, order + 1);
  qk.col(0) = readVector(required(t, ptr, "q"), ptr + "/q", nq);
  for (int k = 1; k <= order; ++k)
    if (const json* v = member(t, ptr, derivativeKey(k))) qk.col(k) = readVector(*v, ptr + "/" + derivativeKey(k), nq);
  return {{0.0}, [qk](double) { return qk; }, 0.0, 0.0, nullptr};
}

SampledTrajectory readPolynomial(const json& t, const std::string& ptr, int nq, int order, const TrajectoryLimits& limits) {
  const int degree = readInteger(required(t, ptr, "degree"), ptr + "/degree");
  if (degree != 5 && degree != 7 && degree != 9) invalidValue(ptr + "/degree", "expected 5, 7 or 9, got " + std::to_string(degree));
  const double duration = readNumber(required(t, ptr, "duration"), ptr + "/duration");
  if (!(duration > 0)) invalidValue(ptr + "/duration", "expected a number > 0 (s), got " + json(duration).dump());
  const int r = (degree + 1) / 2;  // conditions per end: q and derivatives 1..r−1
  Eigen::MatrixXd start(nq, r), goal(nq, r);
  start.col(0) = readVector(required(t, ptr, "start"), ptr + "/start", nq);
  goal.col(0) = readVector(required(t, ptr, "goal"), ptr + "/goal", nq);
  start.rightCols(r - 1) = readEndDerivatives(t, ptr, "start", nq, r - 1);
  goal.rightCols(r - 1) = readEndDerivatives(t, ptr, "goal", nq, r - 1);
  auto move = std::make_shared<trajectory::PolynomialMove>(degree, duration, start, goal);
  return {readEvaluationTimes(t, ptr, 0, duration, limits), [move, order](double time) { return move->derivatives(time, order); },
          0.0, duration, nullptr};
}

// A trajectory's own message under the request's field, without its own "times: " prefix.
[[noreturn]] void invalidTimes(const std::string& field, const std::invalid_argument& e) {
  std::string message = e.what();
  if (message.rfind("times: ", 0) == 0) message.erase(0, 7);
  invalidValue(field, message);
}

SampledTrajectory readWaypoints(const json& t, const std::string& ptr, int nq, int order, const TrajectoryLimits& limits) {
  const Eigen::VectorXd times = readTimes(required(t, ptr, "times"), ptr + "/times", 2, limits.maxWaypoints);
  const Eigen::MatrixXd positions = readPositions(required(t, ptr, "positions"), ptr + "/positions", nq, times.size());
  const Eigen::MatrixXd start = readEndDerivatives(t, ptr, "start", nq, 4), goal = readEndDerivatives(t, ptr, "goal", nq, 4);
  std::shared_ptr<trajectory::WaypointSpline> spline;
  try {
    spline = std::make_shared<trajectory::WaypointSpline>(times, positions, start, goal);
  } catch (const std::invalid_argument& e) {
    invalidTimes(ptr + "/times", e);
  }
  return {readEvaluationTimes(t, ptr, times(0), times(times.size() - 1), limits),
          [spline, order](double time) { return spline->derivatives(time, order); }, times(0), times(times.size() - 1), nullptr};
}

// CSV text: one line per sample, "time, q_1, …, q_n"; blank lines, lines starting with '#'
// and a first line that is not numeric (a header) are skipped.
void readCsv(const std::string& text, const std::string& ptr, int nq, Eigen::VectorXd& times, Eigen::MatrixXd& values,
             int maxSamples) {
  std::vector<double> t;
  std::vector<Eigen::VectorXd> rows;
  std::istringstream lines(text);
  std::string line;
  for (int number = 1; std::getline(lines, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    std::vector<double> cells;
    std::istringstream fields(line);
    std::string cell;
    bool numeric = true;
    while (std::getline(fields, cell, ',')) {
      char* end = nullptr;
      const double x = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str() || cell.find_first_not_of(" \t\r", end - cell.c_str()) != std::string::npos) numeric = false;
      cells.push_back(x);
    }
    if (!numeric && rows.empty() && t.empty()) continue;  // header
    if (!numeric) invalidValue(ptr, "line " + std::to_string(number) + ": not a list of numbers");
    if (static_cast<int>(cells.size()) != nq + 1)
      invalidValue(ptr, "line " + std::to_string(number) + ": expected " + std::to_string(nq + 1) + " numbers (time, then one per joint), got " +
                            std::to_string(cells.size()));
    for (double x : cells)
      if (!std::isfinite(x)) invalidValue(ptr, "line " + std::to_string(number) + ": not finite");
    if (static_cast<int>(t.size()) >= maxSamples) invalidValue(ptr, "more than " + std::to_string(maxSamples) + " samples");
    t.push_back(cells[0]);
    rows.push_back(Eigen::Map<const Eigen::VectorXd>(cells.data() + 1, nq));
  }
  times = Eigen::Map<const Eigen::VectorXd>(t.data(), static_cast<Eigen::Index>(t.size()));
  values.resize(nq, static_cast<Eigen::Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) values.col(static_cast<Eigen::Index>(i)) = rows[i];
}

SampledTrajectory readSamples(const json& t, const std::string& ptr, int nq, int order, const TrajectoryLimits& limits) {
  Eigen::VectorXd times;
  Eigen::MatrixXd values;
  std::string timesField = ptr + "/times";
  if (const json* csv = member(t, ptr, "csv")) {
    readCsv(readString(*csv, ptr + "/csv"), ptr + "/csv", nq, times, values, limits.maxSamples);
    timesField = ptr + "/csv";
    times = readTimes(json(std::vector<double>(times.data(), times.data() + times.size())), timesField, 2, limits.maxSamples);
  } else {
    times = readTimes(required(t, ptr, "times"), timesField, 2, limits.maxSamples);
    values = readPositions(required(t, ptr, "positions"), ptr + "/positions", nq, times.size());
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
  json fit = {{"residual_rms", std::vector<double>(rms.data(), rms.data() + rms.size())},
              {"smoothing", std::vector<double>(smoothing.data(), smoothing.data() + smoothing.size())},
              {"degree", spline->degree()},
              {"samples", times.size()}};
  return {readEvaluationTimes(t, ptr, spline->startTime(), spline->endTime(), limits),
          [spline, order](double time) { return spline->derivatives(time, order); }, spline->startTime(), spline->endTime(),
          std::move(fit)};
}

}  // namespace

std::string derivativeKey(int k) {
  static const char* const kKeys[] = {"q", "qd", "qdd", "qddd", "qdddd"};
  if (k < 5) return kKeys[k];
  std::string key = std::to_string(k);  // not "q" + …: GCC 12 warns falsely there (-Wrestrict, PR 105329)
  key.insert(key.begin(), 'q');
  return key;
}

SampledTrajectory readTrajectory(const json& request, int nq, int order, const TrajectoryLimits& limits) {
  const std::string ptr = "/trajectory";
  const json& t = expectObject(required(request, "", "trajectory"), ptr);
  const std::string& type = readString(required(t, ptr, "type"), ptr + "/type");
  if (type == "state") return readState(t, ptr, nq, order);
  if (type == "polynomial") return readPolynomial(t, ptr, nq, order, limits);
  if (type == "waypoints") return readWaypoints(t, ptr, nq, order, limits);
  if (type == "samples") return readSamples(t, ptr, nq, order, limits);
  invalidValue(ptr + "/type", "expected \"state\", \"polynomial\", \"waypoints\" or \"samples\", got \"" + type + "\"");
}

}  // namespace appell::api
