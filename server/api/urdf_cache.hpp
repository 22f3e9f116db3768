// Inline URDF text -> engine::Model, parsed once per distinct text and kept in a bounded
// least-recently-used cache, so that a client sending the same robot with every request
// (the browser does) pays for the parse once. Thread-safe; used by POST /api/v1/energy.
#pragma once

#include <cstddef>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

#include "engine/model.hpp"
#include "model/urdf_loader.hpp"

namespace appell::api {

class UrdfCache {
 public:
  // At most `capacity` models are kept (>= 1); the least recently used one goes first.
  explicit UrdfCache(std::size_t capacity = 32);

  // The model of `urdfText` loaded with `options`, default gravity, shared and immutable.
  // Throws ApiError 422 "invalid_urdf" (api::urdfError) for text that is not a robot we accept (not cached).
  std::shared_ptr<const engine::Model> model(const std::string& urdfText, const model::LoadOptions& options = {},
                                             const std::string& field = "/urdf");

  std::size_t capacity() const { return capacity_; }
  std::size_t size() const;    // models held
  std::size_t hits() const;    // lookups answered from the cache
  std::size_t misses() const;  // lookups that parsed

 private:
  struct Entry {
    std::string key;  // the text and the options, compared in full: the hash only picks the bucket
    std::shared_ptr<const engine::Model> model;
  };
  using Order = std::list<Entry>;  // front = most recently used

  std::size_t capacity_;
  mutable std::mutex mutex_;
  Order order_;
  std::unordered_multimap<std::size_t, Order::iterator> index_;  // content hash -> entry
  std::size_t hits_ = 0, misses_ = 0;

  Order::iterator findLocked(std::size_t hash, const std::string& key);
};

}  // namespace appell::api
