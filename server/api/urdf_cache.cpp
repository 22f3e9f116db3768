#include "api/urdf_cache.hpp"

#include <functional>

#include <nlohmann/json.hpp>

#include "api/errors.hpp"
#include "api/model_source.hpp"

namespace appell::api {

UrdfCache::UrdfCache(std::size_t capacity) : capacity_(capacity < 1 ? 1 : capacity) {}

namespace {

// The options after the text, behind a NUL that URDF text cannot hold (it is XML).
std::string cacheKey(const std::string& urdfText, const model::LoadOptions& options) {
  nlohmann::json o = {{"locked", options.locked}, {"strict", options.strictInertia}};
  if (options.chain) o["chain"] = {options.chain->root, options.chain->tip};
  return urdfText + '\0' + o.dump();
}

}  // namespace

UrdfCache::Order::iterator UrdfCache::findLocked(std::size_t hash, const std::string& key) {
  const auto [first, last] = index_.equal_range(hash);
  for (auto it = first; it != last; ++it)
    if (it->second->key == key) return it->second;
  return order_.end();
}

std::shared_ptr<const engine::Model> UrdfCache::model(const std::string& urdfText, const model::LoadOptions& options,
                                                      const std::string& field) {
  const std::string key = cacheKey(urdfText, options);
  const std::size_t hash = std::hash<std::string>{}(key);
  {
    std::lock_guard lock(mutex_);
    if (const auto it = findLocked(hash, key); it != order_.end()) {
      order_.splice(order_.begin(), order_, it);
      ++hits_;
      return it->model;
    }
    ++misses_;
  }
  // Parse outside the lock: two threads may parse the same new text once each; one entry is kept.
  std::shared_ptr<const engine::Model> parsed;
  try {
    parsed = std::make_shared<const engine::Model>(model::loadUrdf(urdfText, options));
  } catch (const model::ModelError& e) {
    throw urdfError(e, field);
  }
  std::lock_guard lock(mutex_);
  if (const auto it = findLocked(hash, key); it != order_.end()) {
    order_.splice(order_.begin(), order_, it);
    return it->model;
  }
  order_.push_front({key, parsed});
  index_.emplace(hash, order_.begin());
  while (order_.size() > capacity_) {
    const auto victim = std::prev(order_.end());
    const std::size_t victimHash = std::hash<std::string>{}(victim->key);
    const auto [first, last] = index_.equal_range(victimHash);
    for (auto it = first; it != last; ++it)
      if (it->second == victim) {
        index_.erase(it);
        break;
      }
    order_.pop_back();
  }
  return parsed;
}

std::size_t UrdfCache::size() const {
  std::lock_guard lock(mutex_);
  return order_.size();
}
std::size_t UrdfCache::hits() const {
  std::lock_guard lock(mutex_);
  return hits_;
}
std::size_t UrdfCache::misses() const {
  std::lock_guard lock(mutex_);
  return misses_;
}

}  // namespace appell::api
