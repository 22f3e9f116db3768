// `appell energy --jsonl [--jobs N] [FILE|-]`: one v1 energy request per input line, one
// response per output line, in input order, computed by N worker threads.
#pragma once

#include <functional>
#include <istream>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/urdf_cache.hpp"
#include "model/catalog.hpp"

namespace appell::app {

// The response to one request as one line of text (no newline). Throws api::ApiError for bad input.
std::string responseLine(const nlohmann::json& request, const model::ModelCatalog& catalog, api::UrdfCache& urdfCache);

// Exit statuses: every line answered; some line was bad input; some line failed internally.
constexpr int kBatchOk = 0;
constexpr int kBatchInternalError = 1;
constexpr int kBatchBadInput = 2;

// Answers every line of `input` on `output` with `workers` threads (>= 1), holding at most
// 4 × workers lines in flight. A bad line gets its error document on its line. Returns
// kBatchInternalError if some line failed internally, else kBatchBadInput if some line was
// bad input, else kBatchOk.
int answerLines(std::istream& input, std::ostream& output, const model::ModelCatalog& catalog, unsigned workers);

// The command; `args` are the arguments after `energy` (--jsonl among them). `catalog` is
// called once the flags are known to be good.
int jsonlCommand(const std::vector<std::string>& args, const std::function<const model::ModelCatalog&()>& catalog);

}  // namespace appell::app
