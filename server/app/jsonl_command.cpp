#include "app/jsonl_command.hpp"

#include <sched.h>

#include <algorithm>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <thread>

#include "api/energy_request.hpp"
#include "api/errors.hpp"
#include "api/json_body.hpp"

namespace appell::app {
namespace {

using nlohmann::json;

constexpr unsigned kMaxJobs = 1024;
constexpr unsigned kLinesInFlightPerWorker = 4;

struct Answer {
  std::string text;  // one line, no newline
  int status = kBatchOk;
};


bool isBlank(const std::string& line) { return line.find_first_not_of(" \t\r\n\f\v") == std::string::npos; }

// The same answers as `appell energy FILE` for a file holding this line.
Answer answerLine(const std::string& line, const model::ModelCatalog& catalog, api::UrdfCache& urdfCache) {
  if (isBlank(line))
    return {api::errorText({400, "blank_line", "", "the line is blank; --jsonl expects one request (a JSON object) per line"}),
            kBatchBadInput};
  try {
    return {responseLine(api::parseJsonBody(line, api::kMaxJsonDepth), catalog, urdfCache), kBatchOk};
  } catch (const api::ApiError& e) {
    return {api::errorText(e), kBatchBadInput};
  } catch (const std::exception& e) {
    return {api::errorText({500, "internal", "", std::string("internal error: ") + e.what()}), kBatchInternalError};
  } catch (...) {
    return {api::errorText({500, "internal", "", "internal error"}), kBatchInternalError};
  }
}

// Lines flow reader -> workers -> writer. Line k waits in `pending`, is computed, then waits in
// slot k % window until the writer takes it; the reader does not read line k + window before
// line k is written, so memory holds at most `window` lines and answers.
class LinePipeline {
 public:
  LinePipeline(const model::ModelCatalog& catalog, unsigned workers)
      : catalog_(catalog), window_(kLinesInFlightPerWorker * workers), slots_(window_) {
    for (unsigned i = 0; i < workers; ++i) workers_.emplace_back([this] { work(); });
  }

  int run(std::istream& input, std::ostream& output) {
    std::thread writer([&] { write(output); });
    std::string line;
    while (std::getline(input, line)) {
      std::unique_lock lock(mutex_);
      slotFreed_.wait(lock, [&] { return read_ - written_ < window_; });
      pending_.push_back({read_++, std::move(line)});
      lineQueued_.notify_one();
      line.clear();
    }
    {
      std::lock_guard lock(mutex_);
      inputDone_ = true;
    }
    lineQueued_.notify_all();
    answerReady_.notify_all();
    writer.join();
    for (std::thread& worker : workers_) worker.join();
    return worstStatus_;
  }

 private:
  struct Line {
    std::size_t index;
    std::string text;
  };

  void work() {
    for (;;) {
      Line line;
      {
        std::unique_lock lock(mutex_);
        lineQueued_.wait(lock, [&] { return !pending_.empty() || inputDone_; });
        if (pending_.empty()) return;
        line = std::move(pending_.front());
        pending_.pop_front();
      }
      Answer answer = answerLine(line.text, catalog_, urdfCache_);
      std::lock_guard lock(mutex_);
      slots_[line.index % window_] = std::move(answer);
      if (line.index == written_) answerReady_.notify_one();
    }
  }

  void write(std::ostream& output) {
    for (;;) {
      Answer answer;
      {
        std::unique_lock lock(mutex_);
        const auto nextReady = [&] { return slots_[written_ % window_].has_value(); };
        if (!nextReady()) {
          lock.unlock();
          output.flush();  // nothing to write yet: let a reader of a pipe see what is done
          lock.lock();
          answerReady_.wait(lock, [&] { return nextReady() || (inputDone_ && written_ == read_); });
          if (!nextReady()) return;
        }
        std::optional<Answer>& slot = slots_[written_ % window_];
        answer = std::move(*slot);
        slot.reset();
        ++written_;
      }
      slotFreed_.notify_one();
      output.write(answer.text.data(), static_cast<std::streamsize>(answer.text.size()));
      output.put('\n');
      if (answer.status == kBatchInternalError || (answer.status == kBatchBadInput && worstStatus_ == kBatchOk))
        worstStatus_ = answer.status;
    }
  }

  const model::ModelCatalog& catalog_;
  api::UrdfCache urdfCache_;  // a sweep usually sends the same inline URDF on every line
  const std::size_t window_;

  std::mutex mutex_;
  std::condition_variable lineQueued_, answerReady_, slotFreed_;
  std::deque<Line> pending_;
  std::vector<std::optional<Answer>> slots_;
  std::size_t read_ = 0, written_ = 0;
  bool inputDone_ = false;
  int worstStatus_ = kBatchOk;  // the writer's
  std::vector<std::thread> workers_;
};

int fail(const api::ApiError& error) {
  std::cout << api::errorText(error) << '\n';
  return kBatchBadInput;
}

// The cores this process may run on: taskset, cgroup cpusets (Slurm, containers) narrow them;
// std::thread::hardware_concurrency counts every core of the machine.
unsigned defaultJobs() {
  cpu_set_t allowed;
  if (sched_getaffinity(0, sizeof allowed, &allowed) == 0 && CPU_COUNT(&allowed) > 0)
    return static_cast<unsigned>(CPU_COUNT(&allowed));
  return std::max(1u, std::thread::hardware_concurrency());
}

// A whole decimal integer in 1..kMaxJobs, else nothing.
std::optional<unsigned> parseJobs(const std::string& text) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos || text.size() > 5) return std::nullopt;
  const unsigned long value = std::strtoul(text.c_str(), nullptr, 10);
  if (value < 1 || value > kMaxJobs) return std::nullopt;
  return static_cast<unsigned>(value);
}

const char* const kJsonlUsage =
    "usage: appell energy [FILE|-]\n"
    "       appell energy --jsonl [--jobs N] [FILE|-]\n"
    "\n"
    "Without --jsonl: FILE (or standard input) holds one request; the response is one line.\n"
    "\n"
    "With --jsonl: one request (a JSON object) per line of FILE or standard input, one\n"
    "response per line of standard output, in input order: output line k answers input line k.\n"
    "A bad line (invalid JSON, a rejected request, a blank line) gets its {\"error\": {...}} on\n"
    "its line and the other lines are still answered. Lines are computed on every core; at most\n"
    "4 x N lines are held in memory at a time.\n"
    "\n"
    "  --jobs N   worker threads (default: the number of cores this process may use)\n"
    "\n"
    "Exit status 0 when every line was answered, 2 when some line was bad input, 1 when some\n"
    "line failed with an internal error.\n";

}  // namespace

std::string responseLine(const json& request, const model::ModelCatalog& catalog, api::UrdfCache& urdfCache) {
  return api::energyResponseText(request, catalog, {}, &urdfCache);
}

int answerLines(std::istream& input, std::ostream& output, const model::ModelCatalog& catalog, unsigned workers) {
  // std::cin is tied to std::cout: reading would flush the output from the reader thread while
  // the writer thread writes it. Only the writer touches `output`.
  std::ostream* const tied = input.tie(nullptr);
  LinePipeline pipeline(catalog, std::max(1u, workers));
  const int status = pipeline.run(input, output);
  input.tie(tied);
  return status;
}

int jsonlCommand(const std::vector<std::string>& args, const std::function<const model::ModelCatalog&()>& catalog) {
  std::ios::sync_with_stdio(false);  // before any I/O: buffered standard streams, no C stdio from here on
  unsigned jobs = defaultJobs();
  bool jsonl = false;
  std::optional<std::string> source;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--jsonl") {
      jsonl = true;
      continue;
    }
    if (arg == "--help" || arg == "-h") {
      std::cout << kJsonlUsage;
      return kBatchOk;
    }
    if (arg == "--jobs" || arg.rfind("--jobs=", 0) == 0) {
      std::string value;
      if (arg == "--jobs") {
        if (i + 1 >= args.size()) return fail({400, "usage", "", "--jobs needs a value: the number of worker threads"});
        value = args[++i];
      } else {
        value = arg.substr(7);
      }
      const std::optional<unsigned> parsed = parseJobs(value);
      if (!parsed)
        return fail({400, "usage", "", "--jobs: expected an integer in 1.." + std::to_string(kMaxJobs) + ", got \"" + value + "\""});
      jobs = *parsed;
      continue;
    }
    if (arg.size() > 1 && arg[0] == '-')
      return fail({400, "usage", "", "energy: unknown flag \"" + arg + "\" (flags: --jsonl, --jobs N, --help)"});
    if (source) return fail({400, "usage", "", "energy --jsonl takes at most one FILE argument"});
    source = arg;
  }
  if (!jsonl) return fail({400, "usage", "", "energy: --jobs applies to --jsonl only"});

  std::ifstream file;
  if (source && *source != "-") {
    file.open(*source, std::ios::binary);
    std::error_code ec;
    if (!file || std::filesystem::is_directory(*source, ec))
      return fail({400, "unreadable_request", "", "cannot read request file \"" + *source + "\" (missing, a folder, or unreadable)"});
  }
  std::istream& input = file.is_open() ? static_cast<std::istream&>(file) : std::cin;
  const int status = answerLines(input, std::cout, catalog(), jobs);
  if (!std::cout.flush()) {
    std::cerr << "appell energy --jsonl: cannot write to standard output\n";
    return kBatchInternalError;
  }
  return status;
}

}  // namespace appell::app
