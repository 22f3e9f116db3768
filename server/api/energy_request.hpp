// The v1 energy request -> response (DESIGN.md "Request/response contract"), shared by
// `appell energy` and POST /api/v1/energy.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <cstdint>
#include <future>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "api/duration_tuning.hpp"
#include "api/evaluation.hpp"
#include "api/sensor.hpp"
#include "api/trajectory_request.hpp"
#include "model/catalog.hpp"

namespace appell::api {

class UrdfCache;  // api/urdf_cache.hpp

struct EnergyLimits {
  int maxSamples = 100'000;  // trajectory.samples, and measured samples (CSV, sensor)
  int maxOrder = 6;          // highest energy order p a request may ask for
  // Bytes a response may take, estimated before anything is computed: both its text and the
  // series held in memory to make it (413 response_too_large, naming what reduces it).
  std::size_t maxResponseBytes = std::size_t(256) << 20;
};

// The top-level keys of an energy request.
const std::vector<std::string_view>& energyRequestKeys();

// A request read and checked once (preset expanded, every field typed): what evaluation,
// duration tuning and rendering work on.
struct EnergyRequest {
  std::shared_ptr<const engine::Model> model;  // gravity and payload applied; shared, immutable
  std::vector<int> orders;                     // energy orders p, increasing
  std::vector<std::string> outputs;            // the series keys the response carries, in seriesKeys order
  int precision = 0;                           // significant digits of the series numbers; 0: shortest exact text
  SampledTrajectory trajectory;
  std::optional<SensorSpec> sensor;
  std::optional<DurationLimits> tuneDuration;
  bool jointTrajectory = false;  // "outputs" names "joint_trajectory": the move as a JointTrajectory message
};

// Reads a request whose preset is expanded, for `model` (resolved from it). Throws ApiError
// naming the field; keys other than energyRequestKeys() are for the caller to check.
EnergyRequest readEnergyRequest(const nlohmann::json& request, std::shared_ptr<const engine::Model> model,
                                const EnergyLimits& limits = {});
// Expands the preset, checks the keys, resolves the model and reads the rest. With
// `urdfCache`, inline URDF text is parsed once per distinct text (the HTTP server's cache).
EnergyRequest readEnergyRequest(const nlohmann::json& request, const model::ModelCatalog& catalog,
                                const EnergyLimits& limits = {}, UrdfCache* urdfCache = nullptr);

// The trajectory to evaluate: the request's own; with "tune_duration" the move at the tuned
// duration, or with "trajectory.optimize" the optimized move, kept in `designed`. `design`
// receives the response's members that say how ({"tuning": …} or {"optimization": …}, else {}).
// The result refers to `request` or `designed`, which must outlive it.
const SampledTrajectory& trajectoryToEvaluate(const EnergyRequest& request, std::optional<SampledTrajectory>& designed,
                                              nlohmann::json& design, const ClientGone& clientGone = {});

// A request read and evaluated: everything its response holds, before encoding.
struct EnergyEvaluation {
  std::vector<int> orders;           // energy orders p, increasing
  std::vector<std::string> outputs;  // the series keys the response carries, in seriesKeys order
  int precision = 0;                 // significant digits of the series numbers; 0: shortest exact text
  std::vector<double> time;          // s, one per sample
  Series series;
  // The keys that are always present (joints, joint_types, links, summary, warnings, units)
  // and those the request asked for (fit, simulation, sensor, tuning, optimization); not time and not the series.
  nlohmann::json fixed;
};

// The series keys of a response up to energy order maxOrder: q, qd, … (derivativeKey), energy,
// energy_highest, energy_by_link, energy_gradient, generalized_force (what "outputs" defaults to).
std::vector<std::string> seriesKeys(int maxOrder);
// The outputs sent only when "outputs" names them: the series mass_matrix and equation_terms,
// and joint_trajectory (not a series: the move as one JointTrajectory message; readEnergyRequest
// takes it out of EnergyRequest::outputs).
const std::vector<std::string>& requestedOnlyOutputs();

// Evaluates a request. Throws ApiError for bad input; the results are finite.
EnergyEvaluation evaluateEnergy(const EnergyRequest& request, const ClientGone& clientGone = {});

// The response as a JSON tree; with a precision, its series numbers are the rounded ones the text holds.
nlohmann::json energyDocument(const EnergyEvaluation& evaluation);
// The response as compact JSON text, written directly: it parses to exactly energyDocument().
// Invalid UTF-8 in names from the request is replaced (U+FFFD), never thrown.
std::string energyText(const EnergyEvaluation& evaluation);

struct SeriesPart;  // energy_request.cpp: one series (or one order of it) over the samples

// The same text in pieces, for a response streamed as it is written: what energyText
// concatenates. A piece holds whole samples of a series and is about pieceBytes long (at least
// one sample); each second piece is written on another thread while the one before it is
// written and sent, so that formatting the numbers (std::to_chars, most of the time) takes two cores.
class EnergyTextStream {
 public:
  explicit EnergyTextStream(std::shared_ptr<const EnergyEvaluation> evaluation, std::size_t pieceBytes = std::size_t{1} << 20);
  ~EnergyTextStream();  // waits for a piece being written ahead
  EnergyTextStream(const EnergyTextStream&) = delete;
  EnergyTextStream& operator=(const EnergyTextStream&) = delete;
  // Appends the next piece; false, with nothing appended, once the text is complete.
  bool next(std::string& out);
  // The most the whole text can take (bytes).
  std::size_t bound() const { return bound_; }

 private:
  struct Step;
  struct Cursor {  // what comes next: steps_[step], from sample `sample` of a series
    std::size_t step = 0, sample = 0;
  };
  Cursor pieceEnd(Cursor from) const;
  void write(Cursor from, Cursor to, std::string& out) const;

  std::shared_ptr<const EnergyEvaluation> e_;
  std::size_t pieceBytes_;
  Eigen::VectorXd time_;
  std::vector<Step> steps_;
  std::size_t bound_ = 0;
  Cursor cursor_;
  std::future<std::string> ahead_;  // the piece after the last one returned, being written; it ends at aheadEnd_
  Cursor aheadEnd_;
};

// The response as CBOR (RFC 8949): the same document, every series one typed array (RFC 8746
// tag 86: float64, little endian) of its numbers sample by sample ([sample][joint], for
// mass_matrix [sample][row][column]), its bytes at a multiple of 8 in the answer; "precision"
// does not apply (units.encoding says so).
// Throws ApiError 413 when making it would take more than maxBytes (twice its numbers), or when
// one series would be 4 GiB.
std::string energyCbor(const EnergyEvaluation& evaluation, std::size_t maxBytes);  // the bytes

// readEnergyRequest, evaluateEnergy, then energyDocument.
nlohmann::json energy(const nlohmann::json& request, const model::ModelCatalog& catalog,
                      const EnergyLimits& limits = {}, UrdfCache* urdfCache = nullptr);
// readEnergyRequest, evaluateEnergy, then energyText: the response text `appell energy` and
// POST /api/v1/energy send.
std::string energyResponseText(const nlohmann::json& request, const model::ModelCatalog& catalog,
                               const EnergyLimits& limits = {}, UrdfCache* urdfCache = nullptr);

}  // namespace appell::api
