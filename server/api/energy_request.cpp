#include "api/energy_request.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <span>
#include <system_error>

#include "api/json_fields.hpp"
#include "api/json_text.hpp"
#include "api/model_document.hpp"
#include "api/model_source.hpp"
#include "api/motion_design.hpp"
#include "api/presets.hpp"
#include "trajectory/validation.hpp"

namespace appell::api {

// How one series of the response is laid out: a samples × joints matrix (q^(k)), or an object
// keyed by order ("0", "1", …) of per-sample vectors or samples × joints matrices.
struct SeriesPart {
  std::string order;                     // "" for a series that is not keyed by order
  const Eigen::VectorXd* values = nullptr;  // one number per sample, or
  const Eigen::MatrixXd* rows = nullptr;    // one array per sample, or
  const Eigen::MatrixXd* squares = nullptr; // one n × n matrix per sample: column j = sample j's, flattened

  bool holdsSeries() const { return values != nullptr || rows != nullptr || squares != nullptr; }
};

// n of the n × n matrices of `squares` (n² rows).
static std::size_t squareSide(const Eigen::MatrixXd& squares) {
  return static_cast<std::size_t>(std::lround(std::sqrt(static_cast<double>(squares.rows()))));
}

struct EnergyTextStream::Step {
  std::string text;  // literal text, or
  SeriesPart part;   // an array over the samples
};

namespace {

std::vector<int> readOrders(const json& request, const EnergyLimits& limits) {
  const json* field = member(request, "", "orders");
  if (field == nullptr) return {0, 1, 2, 3};
  if (!field->is_array() || field->empty()) throw ApiError(400, "invalid_field", "/orders", "expected a non-empty array of integers");
  std::set<int> orders;
  for (std::size_t i = 0; i < field->size(); ++i) {
    const std::string ptr = "/orders/" + std::to_string(i);
    const int p = readInteger((*field)[i], ptr);
    if (p < 0 || p > limits.maxOrder) invalidValue(ptr, "expected an energy order 0.." + std::to_string(limits.maxOrder) + ", got " + std::to_string(p));
    orders.insert(p);
  }
  return {orders.begin(), orders.end()};
}

json jointTypes(const engine::Model& model) {
  std::vector<std::string> types(model.nq), user(model.dof);
  for (int i = 0; i < model.nq; ++i) types[i] = model.jointType[i] == engine::JointType::kRevolute ? "revolute" : "prismatic";
  engine::toCoordinateOrder(model, types, user);
  return user;
}

// Per-order unit strings. ∂E^(p)/∂q^(p+1) has the unit of a generalized force times s^(1−p).
json unitsOf(const std::vector<int>& orders) {
  json energy = json::object(), gradient = json::object();
  for (int p : orders) {
    const std::string key = std::to_string(p);
    energy[key] = p == 0 ? "J" : "J/s^" + std::to_string(2 * p);
    gradient[key] = p == 0   ? "N·m·s or N·s"
                    : p == 1 ? "N·m or N"
                             : "N·m/s^" + std::to_string(p - 1) + " or N/s^" + std::to_string(p - 1);
  }
  return {{"time", "s"},
          {"q", "rad (revolute) or m (prismatic); qd, qdd, … per s, s^2, …"},
          {"energy", energy},
          {"energy_highest", energy},
          {"energy_by_link", energy},
          {"energy_gradient", gradient},

          {"generalized_force", {{"0", "N·m or N"}, {"1", "N·m/s or N/s"}, {"2", "N·m/s^2 or N/s^2"}}}};
}

json jointNamesInUserOrder(const engine::Model& model, const std::vector<std::string>& names) {
  std::vector<std::string> user(model.dof);
  engine::toCoordinateOrder(model, names, user);
  return user;
}

// Every moving link, mimic followers' included, in the URDF text's order.
json movingLinks(const engine::Model& model) {
  std::vector<std::string> links(model.nq);
  engine::toDocumentOrder(model, model.bodyNames, links);
  return links;
}

// Trapezoid rule over the samples (0 for a single instant).
double timeIntegral(const std::vector<double>& time, const Eigen::VectorXd& value) {
  double sum = 0;
  for (std::size_t s = 1; s < time.size(); ++s) sum += 0.5 * (time[s] - time[s - 1]) * (value(s) + value(s - 1));
  return sum;
}

// The largest |value| and the first sample holding it: the maximum in one vectorised pass,
// then its place (Eigen's maxCoeff(&index) is a scalar loop). A NaN peak (a sum that
// overflowed; the summary is then refused as not finite) gets the last sample.
std::pair<double, std::size_t> peakMagnitude(const Eigen::Ref<const Eigen::VectorXd>& values) {
  const double peak = values.cwiseAbs().maxCoeff();
  std::size_t at = 0;
  while (at + 1 < static_cast<std::size_t>(values.size()) && std::abs(values(static_cast<Eigen::Index>(at))) != peak) ++at;
  return {peak, at};
}

// Peaks and integrals of the energies; the peak |d^kQ/dt^k| of each joint.
json summaryOf(const engine::Model& model, const std::vector<double>& time, const std::vector<int>& orders,
               const std::vector<Eigen::VectorXd>& energy, const std::vector<Eigen::MatrixXd>& force) {
  json energies = json::object();
  for (int p : orders) {
    Eigen::Index at;
    const double peak = energy[p].maxCoeff(&at);
    energies[std::to_string(p)] = {{"peak", peak}, {"peak_time", time[at]}, {"integral", timeIntegral(time, energy[p])}};
  }
  const json names = jointNamesInUserOrder(model, model.jointNames);
  json forces = json::object();
  for (std::size_t k = 0; k < force.size(); ++k) {
    json perJoint = json::array();
    for (int u = 0; u < model.dof; ++u) {
      const auto [peak, at] = peakMagnitude(force[k].col(u));
      perJoint.push_back({{"joint", names[u]}, {"peak", peak}, {"peak_time", time[at]}});
    }
    forces[std::to_string(k)] = std::move(perJoint);
  }
  return {{"energy", energies}, {"generalized_force", forces}};
}

// The worst excess of each joint over its position and velocity limits (warnings, not errors).
json limitWarnings(const engine::Model& model, const std::vector<double>& time, const Eigen::MatrixXd& q,
                   const Eigen::MatrixXd& qd) {
  json warnings = json::array();
  // Every movable joint against its own limits: each coordinate, and each mimic joint at
  // q = m · q_leader + o, |q̇| = |m| · |q̇_leader|.
  struct Joint {
    std::string name;
    engine::JointType type;
    engine::JointLimits limit;
    int coordinate;
    double multiplier, offset;
  };
  std::vector<engine::JointLimits> limits(model.dof);
  std::vector<std::string> names(model.dof);
  std::vector<engine::JointType> types(model.dof);
  engine::toCoordinateOrder(model, model.limits, limits);
  engine::toCoordinateOrder(model, model.jointNames, names);
  engine::toCoordinateOrder(model, model.jointType, types);
  std::vector<Joint> joints;
  for (int u = 0; u < model.dof; ++u) joints.push_back({names[u], types[u], limits[u], u, 1.0, 0.0});
  for (const engine::MimicJoint& m : engine::mimicJoints(model))
    joints.push_back({m.joint, m.type, m.limits, m.coordinate, m.multiplier, m.offset});
  for (const Joint& joint : joints) {
    const engine::JointLimits& limit = joint.limit;
    struct Check {
      const char* kind;
      Eigen::VectorXd excess;  // > 0 where the limit is exceeded
      Eigen::VectorXd value;
    };
    const Eigen::VectorXd position = (joint.multiplier * q.col(joint.coordinate)).array() + joint.offset;
    const Eigen::VectorXd speed = std::abs(joint.multiplier) * qd.col(joint.coordinate).cwiseAbs();
    // Rounding is not an excess: a move that ends at its limit reaches it within 1e-12 of the range.
    const double range = std::isfinite(limit.upper - limit.lower) ? limit.upper - limit.lower : 0.0;
    const double positionSlack = 1e-12 * std::max(1.0, range), speedSlack = 1e-12 * std::max(1.0, limit.velocity);
    const Check checks[] = {
        {"position_limit", (position.array() - limit.upper).max(limit.lower - position.array()).matrix(), position},
        {"velocity_limit", (speed.array() - limit.velocity).matrix(), speed}};
    for (const Check& c : checks) {
      Eigen::Index at;
      const double slack = std::string(c.kind) == "velocity_limit" ? speedSlack : positionSlack;
      if (c.excess.maxCoeff(&at) <= slack) continue;
      const double bound = std::string(c.kind) == "velocity_limit" ? limit.velocity
                           : c.value(at) > limit.upper             ? limit.upper
                                                                   : limit.lower;
      // The message is for people: 4 significant digits and units ("value" and "limit" are exact).
      const bool speed = std::string(c.kind) == "velocity_limit";
      const std::string unit = std::string(joint.type == engine::JointType::kRevolute ? "rad" : "m") + (speed ? "/s" : "");
      // (with the digits that tell the value from the limit: not "speed 2 rad/s exceeds its limit 2 rad/s")
      const int digits = trajectory::digitsApart(c.value(at), bound, 4);
      const auto shown = [digits](double x) { return trajectory::formatNumber(x, digits); };
      warnings.push_back({{"kind", c.kind},
                          {"joint", joint.name},
                          {"time", time[at]},
                          {"value", c.value(at)},
                          {"limit", bound},
                          {"message", joint.name + ": " + (speed ? "speed " : "position ") + shown(c.value(at)) + " " +
                                          unit + " exceeds its limit " + shown(bound) + " " + unit + " at t = " +
                                          shown(time[at]) + " s"}});
    }
  }
  return warnings;
}

// True when every number in `value` is finite (what the response's text can hold).
bool allFinite(const json& value) {
  if (value.is_number_float()) return std::isfinite(value.get<double>());
  if (value.is_structured())
    for (const json& item : value)
      if (!allFinite(item)) return false;
  return true;
}

std::string joined(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& name : names) text += (text.empty() ? "" : ", ") + name;
  return text;
}

// request["outputs"]: the series to send, in seriesKeys order; absent: all of them.
std::vector<std::string> readOutputs(const json& request, int maxOrder) {
  std::vector<std::string> valid = seriesKeys(maxOrder);
  const json* field = member(request, "", "outputs");
  if (field == nullptr) return valid;
  for (const std::string& key : requestedOnlyOutputs()) valid.push_back(key);
  if (!field->is_array()) wrongType("/outputs", "an array of series names (" + joined(valid) + ")", *field);
  std::vector<int> listedAt(valid.size(), -1);  // per valid name: its index in the request, -1 if not listed
  for (std::size_t i = 0; i < field->size(); ++i) {
    const std::string ptr = "/outputs/" + std::to_string(i);
    const std::string& name = readString((*field)[i], ptr);
    const auto found = std::find(valid.begin(), valid.end(), name);
    if (found == valid.end()) {
      std::string hint;
      for (int k = derivativeOrderFor(maxOrder) + 1; k <= derivativeOrderFor(6); ++k)
        if (name == derivativeKey(k))
          hint = " (" + name + " needs an energy order >= " + std::to_string(k - 1) + " in \"orders\")";
      for (const char* always : {"joints", "joint_types", "links", "mimic", "time", "summary", "warnings", "units"})
        if (name == always) hint = " (" + name + " is always in the response)";
      for (const char* asked : {"fit", "sensor", "tuning", "simulation", "optimization"})
        if (name == asked) hint = " (" + name + " is in the response when the request asks for it)";
      invalidValue(ptr, "expected one of " + joined(valid) + ", got \"" + name + "\"" + hint);
    }
    int& at = listedAt[found - valid.begin()];
    if (at >= 0) invalidValue(ptr, "\"" + name + "\" is listed twice (also at /outputs/" + std::to_string(at) + ")");
    at = static_cast<int>(i);
  }
  std::vector<std::string> outputs;
  for (std::size_t v = 0; v < valid.size(); ++v)
    if (listedAt[v] >= 0) outputs.push_back(valid[v]);
  return outputs;
}

// request["precision"]: significant digits of the series numbers; absent: the shortest exact text.
int readPrecision(const json& request) {
  const json* field = member(request, "", "precision");
  if (field == nullptr) return kShortestDigits;
  const int digits = readInteger(*field, "/precision");
  if (digits < 1 || digits > 17) invalidValue("/precision", "expected 1..17 significant digits, got " + std::to_string(digits));
  return digits;
}

// The parts of the series `key`, in the order of their keys as a JSON object sorts them (the
// orders are single digits, 0..6, and come in increasing order).
std::vector<SeriesPart> partsOf(const EnergyEvaluation& e, const std::string& key) {
  const Series& s = e.series;
  std::vector<SeriesPart> parts;
  const auto perOrder = [&](const auto& series, auto member) {
    for (int p : e.orders) {
      SeriesPart part{std::to_string(p)};
      part.*member = &series[p];
      parts.push_back(part);
    }
  };
  if (key == "energy") perOrder(s.energy, &SeriesPart::values);
  else if (key == "energy_highest") perOrder(s.highest, &SeriesPart::values);
  else if (key == "energy_by_link") perOrder(s.byLink, &SeriesPart::rows);
  else if (key == "energy_gradient") perOrder(s.gradient, &SeriesPart::rows);
  else if (key == "generalized_force")
    for (int k = 0; k <= kForceOrder; ++k) parts.push_back({std::to_string(k), nullptr, &s.force[k]});
  else if (key == "equation_terms") perOrder(s.equationTerms, &SeriesPart::rows);
  else if (key == "mass_matrix") parts.push_back({"", nullptr, nullptr, &s.massMatrix});
  else
    for (std::size_t k = 0; k < s.motion.size(); ++k)
      if (derivativeKey(static_cast<int>(k)) == key) parts.push_back({"", nullptr, &s.motion[k]});
  return parts;
}

json valuesJson(const Eigen::VectorXd& v, int digits) {
  json values = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) values.push_back(roundedJsonNumber(v(i), digits));
  return values;
}

json rowsJson(const Eigen::MatrixXd& m, int digits) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(roundedJsonNumber(m(r, c), digits));
    rows.push_back(std::move(row));
  }
  return rows;
}

// Per sample, its n × n matrix as n rows (column j of `squares` holds sample j's, flattened).
json squaresJson(const Eigen::MatrixXd& squares, int digits) {
  const auto n = static_cast<Eigen::Index>(squareSide(squares));
  json samples = json::array();
  for (Eigen::Index j = 0; j < squares.cols(); ++j)
    samples.push_back(rowsJson(squares.col(j).reshaped(n, n).transpose(), digits));
  return samples;
}

json seriesJson(const EnergyEvaluation& e, const std::string& key) {
  const std::vector<SeriesPart> parts = partsOf(e, key);
  const auto partJson = [&](const SeriesPart& part) {
    return part.values != nullptr ? valuesJson(*part.values, e.precision)
           : part.rows != nullptr ? rowsJson(*part.rows, e.precision)
                                  : squaresJson(*part.squares, e.precision);
  };
  if (parts.size() == 1 && parts[0].order.empty()) return partJson(parts[0]);
  json byOrder = json::object();
  for (const SeriesPart& part : parts) byOrder[part.order] = partJson(part);
  return byOrder;
}

// The numbers of one sample of a series part: 1 (values), a row's width, or n × n.
std::size_t numbersPerSample(const SeriesPart& part) {
  return part.values != nullptr ? 1 : part.rows != nullptr ? static_cast<std::size_t>(part.rows->cols())
                                                           : static_cast<std::size_t>(part.squares->rows());
}

// Samples [from, to) of a part's array as its elements (a comma before each but the first of all).
// The text grows by blocks of samples, each made room for (zero-filled by resize) while it is
// in the cache.
void appendSamples(std::string& out, const SeriesPart& part, std::size_t from, std::size_t to, int digits) {
  constexpr std::size_t kSamplesPerBlock = 64;
  const std::size_t width = numbersPerSample(part);
  char* at = nullptr;
  const auto row = [&](auto value, std::size_t count) {
    *at++ = '[';
    for (std::size_t c = 0; c < count; ++c) {
      if (c > 0) *at++ = ',';
      at = writeJsonNumber(at, value(c), digits);
    }
    *at++ = ']';
  };
  for (std::size_t block = from; block < to; block += kSamplesPerBlock) {
    const std::size_t end = std::min(to, block + kSamplesPerBlock), start = out.size();
    out.resize(start + (end - block) * (width * kMaxJsonNumberChars + 2 * width + 4));
    at = out.data() + start;
    for (std::size_t j = block; j < end; ++j) {
      if (j > 0) *at++ = ',';
      const auto sample = static_cast<Eigen::Index>(j);
      if (part.values != nullptr) {
        at = writeJsonNumber(at, (*part.values)(sample), digits);
      } else if (part.rows != nullptr) {
        row([&](std::size_t c) { return (*part.rows)(sample, static_cast<Eigen::Index>(c)); }, width);
      } else {  // column j holds sample j's n × n matrix (symmetric), as n rows
        const std::size_t n = squareSide(*part.squares);
        *at++ = '[';
        for (std::size_t r = 0; r < n; ++r) {
          if (r > 0) *at++ = ',';
          row([&](std::size_t c) { return (*part.squares)(static_cast<Eigen::Index>(r * n + c), sample); }, n);
        }
        *at++ = ']';
      }
    }
    out.resize(static_cast<std::size_t>(at - out.data()));
  }
}

}  // namespace

std::vector<std::string> seriesKeys(int maxOrder) {
  std::vector<std::string> keys;
  for (int k = 0; k <= derivativeOrderFor(maxOrder); ++k) keys.push_back(derivativeKey(k));
  for (const char* key : {"energy", "energy_highest", "energy_by_link", "energy_gradient", "generalized_force"})
    keys.push_back(key);
  return keys;
}

const std::vector<std::string>& requestedOnlyOutputs() {
  static const std::vector<std::string> keys = {"mass_matrix", "equation_terms", "joint_trajectory"};
  return keys;
}

const std::vector<std::string_view>& energyRequestKeys() {
  static const std::vector<std::string_view> keys = {
      "preset", "model",   "urdf",   "chain",         "locked",  "strict_inertia", "gravity",
      "payload", "orders", "trajectory", "sensor", "tune_duration", "outputs", "precision"};
  return keys;
}

// A time from the start as builtin_interfaces/Duration holds it: whole seconds (int32) and
// nanoseconds, rounded to the nearest nanosecond; t in [0, 2³¹ − 1] s.
struct RosDuration {
  long long sec, nanosec;
};
RosDuration rosDuration(double t) {
  const double sec = std::floor(t);
  const long long nanosec = std::llround((t - sec) * 1e9);
  if (nanosec >= 1'000'000'000) return {static_cast<long long>(sec) + 1, nanosec - 1'000'000'000};
  return {static_cast<long long>(sec), nanosec};
}
constexpr double kLongestRosDuration = 2147483647.0;  // s: Duration's int32 seconds

// The move at the samples as a trajectory_msgs/JointTrajectory (positions, velocities,
// accelerations; time_from_start from the first sample), for a controller to play.
json jointTrajectoryDocument(const engine::Model& model, const std::vector<double>& time, const std::vector<Eigen::MatrixXd>& motion) {
  const std::vector<std::string> names = engine::coordinateNames(model);
  json points = json::array();
  const auto row = [](const Eigen::MatrixXd& m, std::size_t j) { return std::vector<double>(m.row(j).begin(), m.row(j).end()); };
  for (std::size_t j = 0; j < time.size(); ++j) {
    const RosDuration d = rosDuration(time[j] - time.front());
    points.push_back({{"positions", row(motion[0], j)},
                      {"velocities", row(motion[1], j)},
                      {"accelerations", row(motion[2], j)},
                      {"effort", json::array()},
                      {"time_from_start", {{"sec", d.sec}, {"nanosec", d.nanosec}}}});
  }
  return {{"header", {{"stamp", {{"sec", 0}, {"nanosec", 0}}}, {"frame_id", ""}}}, {"joint_names", names}, {"points", std::move(points)}};
}

bool needsMassMatrix(const std::vector<std::string>& outputs) {
  return std::any_of(outputs.begin(), outputs.end(),
                     [](const std::string& key) { return key == "mass_matrix" || key == "equation_terms"; });
}

// The budget of a request, before it is computed: the series held in memory (8 bytes a
// number, every series of the orders, whatever `outputs` sends) and the text of the reply
// (the sent series at most 24 bytes a number in the shortest form, precision + 8 with
// "precision"; the accelerometer's series).
void checkBudget(const EnergyRequest& r, const EnergyLimits& limits) {
  const double samples = static_cast<double>(r.trajectory.time.size());
  const double n = r.model->nq, energies = r.orders.back() + 1, motion = derivativeOrderFor(r.orders.back()) + 1;
  const bool mass = needsMassMatrix(r.outputs);
  const double dof = r.model->dof;
  const double held = 8 * samples * (n * (motion + 2 * energies + kForceOrder + 1) + 2 * energies +
                                      (mass ? dof * dof + energies * dof : 0));
  double sent = 1;  // time
  if (r.jointTrajectory) sent += 3 * dof;  // positions, velocities, accelerations
  for (const std::string& key : r.outputs) {
    const double orders = static_cast<double>(r.orders.size());
    sent += key == "energy" || key == "energy_highest"          ? orders
            : key == "energy_by_link" || key == "energy_gradient" ? orders * n
            : key == "generalized_force"                          ? (kForceOrder + 1) * n
            : key == "mass_matrix"                                ? dof * dof
            : key == "equation_terms"                             ? orders * dof
                                                                  : n;  // q, qd, …
  }
  const double perNumber = r.precision == kShortestDigits ? 24 : r.precision + 8;
  double text = sent * samples * perNumber;
  if (r.sensor) text += 24 * (samples + 5 * (r.sensor->measured ? static_cast<double>(r.sensor->measured->rows()) : 0));
  const double budget = static_cast<double>(limits.maxResponseBytes);
  if (held <= budget && text <= budget) return;
  const auto megabytes = [](double bytes) { return trajectory::formatNumber(bytes / 1e6, 3) + " MB"; };
  throw ApiError(413, "response_too_large", "/trajectory/samples",
                 "the response would take about " + megabytes(std::max(held, text)) + " (" + megabytes(text) + " of text, " +
                     megabytes(held) + " of series), above this server's " + megabytes(budget) +
                     "; ask for fewer \"samples\", fewer \"outputs\", a lower \"precision\" or fewer \"orders\"");
}

EnergyRequest readEnergyRequest(const json& request, std::shared_ptr<const engine::Model> model, const EnergyLimits& limits) {
  EnergyRequest r;
  r.model = std::move(model);
  const int dof = r.model->dof;
  r.orders = readOrders(request, limits);
  r.outputs = readOutputs(request, r.orders.back());
  if (const auto message = std::find(r.outputs.begin(), r.outputs.end(), "joint_trajectory"); message != r.outputs.end()) {
    r.jointTrajectory = true;
    r.outputs.erase(message);
  }
  r.precision = readPrecision(request);
  const TrajectoryLimits trajectoryLimits{limits.maxSamples};
  r.trajectory = readTrajectory(request, *r.model, trajectoryLimits, derivativeOrderFor(r.orders.back()));
  if (const json* sensor = member(request, "", "sensor")) {
    r.sensor = readSensor(*sensor, *r.model, trajectoryLimits);
    // its readings at the samples are known; a comparison searches delays between them
    if (r.trajectory.type == "simulation" && r.sensor->measured)
      invalidValue("/sensor/measured", "a simulated motion is known at its samples only: compare measurements with a given "
                                       "motion (samples, waypoints or polynomial), e.g. the simulation's q as samples");
  }
  if (r.jointTrajectory) {  // the message's times as it holds them: whole nanoseconds, increasing
    const std::vector<double>& time = r.trajectory.time;
    if (!time.empty() && time.back() - time.front() > kLongestRosDuration)
      invalidValue("/outputs", "a joint_trajectory message holds times from its start up to 2,147,483,647 s (int32 seconds); "
                               "the samples span " + trajectory::formatNumber(time.back() - time.front()) + " s");
    for (std::size_t j = 1; j < time.size(); ++j) {
      const RosDuration a = rosDuration(time[j - 1] - time.front()), b = rosDuration(time[j] - time.front());
      if (!(b.sec > a.sec || (b.sec == a.sec && b.nanosec > a.nanosec)))
        invalidValue("/outputs", "a joint_trajectory message needs increasing times, in whole nanoseconds: the samples' time " +
                                     std::to_string(j) + " does not follow the one before it by 1 ns or more");
    }
  }
  if (const json* tuning = member(request, "", "tune_duration")) {
    if (r.trajectory.optimize)
      invalidValue("/tune_duration", "give either \"tune_duration\" or \"trajectory.optimize\": an optimized move keeps its duration");
    r.tuneDuration = readDurationLimits(*tuning, dof);
  }
  checkBudget(r, limits);
  return r;
}

EnergyRequest readEnergyRequest(const json& request, const model::ModelCatalog& catalog, const EnergyLimits& limits,
                                UrdfCache* urdfCache) {
  if (expectObject(request, "").contains("preset"))  // expanded once: a request without one is read as it is
    return readEnergyRequest(expandPreset(request), catalog, limits, urdfCache);
  expectKeys(request, "", energyRequestKeys());
  return readEnergyRequest(request, resolveModel(request, catalog, urdfCache), limits);
}

const SampledTrajectory& trajectoryToEvaluate(const EnergyRequest& request, std::optional<SampledTrajectory>& designed,
                                              json& design, const ClientGone& clientGone) {
  design = json::object();
  if (request.trajectory.optimize)
    return designed.emplace(optimizedTrajectory(request.trajectory, *request.model, design["optimization"], clientGone));
  if (request.tuneDuration)
    return designed.emplace(tuneDuration(request.trajectory, *request.tuneDuration, *request.model, design["tuning"]));
  return request.trajectory;
}

EnergyEvaluation evaluateEnergy(const EnergyRequest& request, const ClientGone& clientGone) {
  const engine::Model& model = *request.model;
  EnergyEvaluation e;
  e.orders = request.orders;
  e.outputs = request.outputs;
  e.precision = request.precision;
  const int maxOrder = e.orders.back();
  json design;
  std::optional<SampledTrajectory> designed;
  const SampledTrajectory& trajectory = trajectoryToEvaluate(request, designed, design, clientGone);
  engine::EvaluatorOptions options;
  options.massMatrix = needsMassMatrix(e.outputs);
  engine::Evaluator evaluator(model, maxOrder, kForceOrder, options);
  e.series = evaluateSeries(model, trajectory, evaluator, maxOrder, clientGone);
  e.time = trajectory.time;

  json& fixed = e.fixed;
  fixed = {{"joints", jointNamesInUserOrder(model, model.jointNames)},
           {"joint_types", jointTypes(model)},
           {"links", movingLinks(model)},
           {"mimic", mimicDocument(model)}};
  fixed["summary"] = summaryOf(model, e.time, e.orders, e.series.energy, e.series.force);
  if (trajectory.summary.is_object()) fixed["summary"].update(trajectory.summary);
  fixed["warnings"] = modelWarnings(model);
  if (trajectory.warnings.is_array())
    for (const json& w : trajectory.warnings) fixed["warnings"].push_back(w);
  for (json& w : limitWarnings(model, e.time, e.series.motion[0], e.series.motion[1])) fixed["warnings"].push_back(std::move(w));
  if (!trajectory.fit.is_null()) fixed["fit"] = trajectory.fit;
  if (!trajectory.simulation.is_null()) fixed["simulation"] = trajectory.simulation;
  if (request.sensor) fixed["sensor"] = sensorResponse(*request.sensor, model, trajectory);
  fixed.update(design);  // "tuning" or "optimization"
  if (request.jointTrajectory) fixed["joint_trajectory"] = jointTrajectoryDocument(model, e.time, e.series.motion);
  fixed["units"] = unitsOf(e.orders);
  if (options.massMatrix) {
    fixed["units"]["equation_terms"] = fixed["units"]["energy_gradient"];
    fixed["units"]["mass_matrix"] = "kg·m² between revolute joints, kg·m between a revolute and a prismatic one, kg between prismatic ones";
  }
  // The series were checked sample by sample; sums over them (the summary's integrals) may still overflow.
  if (!allFinite(fixed))
    throw ApiError(422, "non_finite_result", "/trajectory", "a summary of the series is not finite: the motion is too large for double precision");
  return e;
}

json energyDocument(const EnergyEvaluation& e) {
  json response = e.fixed;
  response["time"] = e.time;
  for (const std::string& key : e.outputs) response[key] = seriesJson(e, key);
  return response;
}

// The members in key order, as nlohmann::json (a sorted map) writes them: literal text, and the
// series' arrays, written a block of samples at a time.
EnergyTextStream::EnergyTextStream(std::shared_ptr<const EnergyEvaluation> evaluation, std::size_t pieceBytes)
    : e_(std::move(evaluation)), pieceBytes_(std::max<std::size_t>(1, pieceBytes)) {
  const EnergyEvaluation& e = *e_;
  std::map<std::string, std::vector<Step>> members;
  for (const auto& [key, value] : e.fixed.items()) members[key].push_back({jsonText(value), {}});
  time_ = Eigen::Map<const Eigen::VectorXd>(e.time.data(), static_cast<Eigen::Index>(e.time.size()));
  SeriesPart time{"", &time_};
  members["time"].push_back({"", time});
  for (const std::string& key : e.outputs) {
    const std::vector<SeriesPart> parts = partsOf(e, key);
    std::vector<Step>& steps = members[key];
    if (parts.size() == 1 && parts[0].order.empty()) {
      steps.push_back({"", parts[0]});
      continue;
    }
    for (std::size_t i = 0; i < parts.size(); ++i) steps.push_back({(i == 0 ? "{\"" : ",\"") + parts[i].order + "\":", parts[i]});
    steps.push_back({"}", {}});
    if (parts.empty()) steps.front().text = "{}";
  }
  steps_.push_back({"{", {}});
  for (auto& [key, steps] : members) {
    steps_.push_back({(steps_.size() > 1 ? ",\"" : "\"") + key + "\":", {}});
    for (Step& step : steps) {
      if (!step.part.holdsSeries()) {
        steps_.push_back({std::move(step.text), {}});
      } else {
        if (!step.text.empty()) steps_.push_back({std::move(step.text), {}});
        steps_.push_back({"", step.part});
      }
    }
  }
  steps_.push_back({"}", {}});
  for (const Step& step : steps_)
    bound_ += step.text.size() + (!step.part.holdsSeries()
                                      ? 0
                                      : e.time.size() * (numbersPerSample(step.part) * (kMaxJsonNumberChars + 2) + 4) + 2);
}

EnergyTextStream::~EnergyTextStream() {
  if (ahead_.valid()) ahead_.wait();
}

// The end of the piece that starts at `from`: about pieceBytes_ of text, at ~20 bytes a number.
EnergyTextStream::Cursor EnergyTextStream::pieceEnd(Cursor from) const {
  const std::size_t samples = e_->time.size();
  std::size_t bytes = 0;
  Cursor c = from;
  while (c.step < steps_.size() && bytes < pieceBytes_) {
    const Step& step = steps_[c.step];
    if (!step.part.holdsSeries()) {
      bytes += step.text.size();
      c = {c.step + 1, 0};
      continue;
    }
    const std::size_t perSample = numbersPerSample(step.part) * 20 + 2;
    const std::size_t to = std::min(samples, c.sample + std::max<std::size_t>(1, (pieceBytes_ - bytes) / perSample));
    bytes += (to - c.sample) * perSample;
    c = to == samples ? Cursor{c.step + 1, 0} : Cursor{c.step, to};
  }
  return c;
}

// The text from `from` up to `to`: literal steps whole, series from their samples on.
void EnergyTextStream::write(Cursor from, Cursor to, std::string& out) const {
  const std::size_t samples = e_->time.size();
  if (out.empty()) out.reserve(std::min(2 * pieceBytes_, bound_));  // a piece's numbers take less than twice pieceEnd's estimate
  for (Cursor c = from; c.step < to.step || (c.step == to.step && c.sample < to.sample);) {
    const Step& step = steps_[c.step];
    if (!step.part.holdsSeries()) {
      out += step.text;
      c = {c.step + 1, 0};
      continue;
    }
    const std::size_t end = c.step == to.step ? to.sample : samples;
    if (c.sample == 0) out += '[';
    appendSamples(out, step.part, c.sample, end, step.part.values == &time_ ? kShortestDigits : e_->precision);
    if (end < samples) {
      c.sample = end;
      continue;
    }
    out += ']';
    c = {c.step + 1, 0};
  }
}

bool EnergyTextStream::next(std::string& out) {
  if (ahead_.valid()) {  // written meanwhile
    if (out.empty()) out = ahead_.get();
    else out += ahead_.get();
    cursor_ = aheadEnd_;
    return true;
  }
  if (cursor_.step >= steps_.size()) return false;
  const Cursor end = pieceEnd(cursor_);
  if (end.step < steps_.size()) {
    aheadEnd_ = pieceEnd(end);
    try {
      ahead_ = std::async(std::launch::async, [this, end, to = aheadEnd_] {
        std::string piece;
        write(end, to, piece);
        return piece;
      });
    } catch (const std::system_error&) {  // no thread to be had: this piece alone, here
    }
  }
  try {
    write(cursor_, end, out);
  } catch (...) {  // the piece ahead does not follow a piece never returned
    if (ahead_.valid()) ahead_.wait();
    ahead_ = {};
    throw;
  }
  cursor_ = end;
  return true;
}

std::string energyText(const EnergyEvaluation& evaluation) {
  // The stream over a copy-free view: the evaluation outlives it here.
  EnergyTextStream stream(std::shared_ptr<const EnergyEvaluation>(&evaluation, [](const EnergyEvaluation*) {}));
  std::string out;
  out.reserve(stream.bound());
  while (stream.next(out)) {
  }
  return out;
}

namespace {

// The energy response as CBOR, written member by member: nlohmann's encoding for the members
// that are not series; each series' typed array with its bytes at a multiple of 8 in the answer,
// so that a decoder can hand out a float64 view of the answer itself (JavaScript's Float64Array
// must be aligned). What aligns them is the width of the heads before them: a length or a tag
// may be written in more bytes than it needs (RFC 8949 §3: "preferred serialization" is a
// recommendation; every decoder reads the longer forms).
class AlignedCborWriter {
 public:
  std::string out;  // bytes

  void mapHead(std::size_t members) { head(kMap, members, shortestWidth(members)); }
  void key(std::string_view text) { keyWithWidth(text, shortestWidth(text.size())); }
  void value(const json& v) { json::to_cbor(v, out); }
  // key, then tag 86 and the byte string of `values`, its first byte at a multiple of 8
  template <class Fill>
  void typedArrayMember(std::string_view keyText, std::size_t values, Fill fill) {
    const std::size_t bytes = values * sizeof(double);
    int keyWidth = -1, tagWidth = -1, lengthWidth = -1;
    std::size_t fewest = std::numeric_limits<std::size_t>::max();
    for (int k : kWidths)
      for (int t : kWidths)
        for (int l : kWidths) {
          if (k < shortestWidth(keyText.size()) || t < shortestWidth(kFloat64LittleEndian) || l < shortestWidth(bytes)) continue;
          const std::size_t heads = 3 + k + keyText.size() + t + l;
          if ((out.size() + heads) % 8 == 0 && heads < fewest) {
            fewest = heads;
            keyWidth = k, tagWidth = t, lengthWidth = l;
          }
        }
    // With a 4-byte length (arrays below 4 GiB, which energyCbor ensures) every residue is reached.
    if (keyWidth < 0) throw std::logic_error("CBOR: no head widths align a typed array");
    keyWithWidth(keyText, keyWidth);
    head(kTag, kFloat64LittleEndian, tagWidth);
    head(kBytes, bytes, lengthWidth);
    const std::size_t first = out.size();
    out.resize(first + bytes);
    fill(reinterpret_cast<std::uint8_t*>(out.data() + first));
  }

 private:
  static constexpr std::uint8_t kBytes = 2, kText = 3, kMap = 5, kTag = 6;  // major types
  static constexpr std::uint64_t kFloat64LittleEndian = 86;                 // RFC 8746
  static constexpr int kWidths[] = {0, 1, 2, 4, 8};                          // bytes after the initial one

  static int shortestWidth(std::uint64_t v) { return v < 24 ? 0 : v < 256 ? 1 : v < 65536 ? 2 : v < (1ull << 32) ? 4 : 8; }
  void head(std::uint8_t major, std::uint64_t v, int width) {
    const std::uint8_t info = width == 0 ? static_cast<std::uint8_t>(v) : width == 1 ? 24 : width == 2 ? 25 : width == 4 ? 26 : 27;
    out.push_back(static_cast<char>(major << 5 | info));
    for (int b = width - 1; b >= 0; --b) out.push_back(static_cast<char>(v >> (8 * b)));  // big endian
  }
  void keyWithWidth(std::string_view text, int width) {
    head(kText, text.size(), width);
    out.insert(out.end(), text.begin(), text.end());
  }
};

}  // namespace

std::string energyCbor(const EnergyEvaluation& e, std::size_t maxBytes) {
  static_assert(std::endian::native == std::endian::little, "typed arrays are written little endian");
  const std::size_t samples = e.time.size();
  const Eigen::VectorXd time = Eigen::Map<const Eigen::VectorXd>(e.time.data(), static_cast<Eigen::Index>(samples));
  std::map<std::string, std::vector<SeriesPart>> series;  // per output: its parts
  std::size_t numbers = samples, widest = 1;
  for (const std::string& key : e.outputs)
    for (const SeriesPart& part : series[key] = partsOf(e, key)) {
      numbers += samples * numbersPerSample(part);
      widest = std::max(widest, numbersPerSample(part));
    }
  // Twice the numbers' bytes: the answer, and a copy while it grows or is sent.
  if (2 * 8 * static_cast<double>(numbers) > static_cast<double>(maxBytes) ||
      8 * static_cast<double>(samples * widest) >= 4294967296.0)  // one typed array of 4 GiB or more
    throw ApiError(413, "response_too_large", "/trajectory/samples",
                   "the CBOR response would take about " + trajectory::formatNumber(16e-6 * static_cast<double>(numbers), 3) +
                       " MB to make, above this server's " + trajectory::formatNumber(1e-6 * static_cast<double>(maxBytes), 3) +
                       " MB (or one of its series 4 GiB); ask for fewer \"samples\", fewer \"outputs\" or fewer \"orders\"");
  AlignedCborWriter w;
  w.out.reserve(8 * numbers + (std::size_t{64} << 10));
  // a part's numbers sample by sample, little endian
  const auto member = [&](std::string_view key, const SeriesPart& part) {
    const std::size_t width = numbersPerSample(part);
    w.typedArrayMember(key, samples * width, [&](std::uint8_t* at) {
      const auto put = [&at](double v) {
        std::memcpy(at, &v, sizeof v);
        at += sizeof v;
      };
      for (std::size_t j = 0; j < samples; ++j) {
        const auto s = static_cast<Eigen::Index>(j);
        for (std::size_t c = 0; c < width; ++c) {
          const auto k = static_cast<Eigen::Index>(c);
          put(part.values != nullptr ? (*part.values)(s) : part.rows != nullptr ? (*part.rows)(s, k) : (*part.squares)(k, s));
        }
      }
    });
  };
  // The members in the order of a JSON object's keys (nlohmann's, sorted): the fixed ones, time, the series.
  std::map<std::string, std::function<void(const std::string&)>> members;
  for (const auto& [key, value] : e.fixed.items())
    members[key] = [&w, &value = value](const std::string& k) {
      w.key(k);
      if (k != "units") return w.value(value);
      json units = value;
      units["encoding"] =
          "CBOR: every series is one RFC 8746 typed array (tag 86, float64 little endian) of its numbers sample by sample "
          "([sample][joint]; mass_matrix [sample][row][column]), its bytes at a multiple of 8 in the answer; precision does "
          "not apply";
      w.value(units);
    };
  members["time"] = [&](const std::string& k) { member(k, SeriesPart{"", &time}); };
  for (const auto& [key, parts] : series)
    members[key] = [&](const std::string& k) {
      if (parts.size() == 1 && parts[0].order.empty()) return member(k, parts[0]);
      w.key(k);
      w.mapHead(parts.size());
      for (const SeriesPart& part : parts) member(part.order, part);
    };
  w.mapHead(members.size());
  for (const auto& [key, write] : members) write(key);
  return std::move(w.out);
}

json energy(const json& request, const model::ModelCatalog& catalog, const EnergyLimits& limits, UrdfCache* urdfCache) {
  return energyDocument(evaluateEnergy(readEnergyRequest(request, catalog, limits, urdfCache)));
}

std::string energyResponseText(const json& request, const model::ModelCatalog& catalog, const EnergyLimits& limits,
                               UrdfCache* urdfCache) {
  return energyText(evaluateEnergy(readEnergyRequest(request, catalog, limits, urdfCache)));
}

}  // namespace appell::api
