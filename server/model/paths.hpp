// Whether a path lies in a folder, for the checks that keep a server inside the folders its
// command line names.
#pragma once

#include <filesystem>

namespace appell::model {

// True when `inner` is `folder` or lies below it, element by element (/a/bc is not in /a/b);
// both absolute and normalised (real paths, for a check through symbolic links).
inline bool isInsideFolder(const std::filesystem::path& inner, const std::filesystem::path& folder) {
  auto i = inner.begin();
  for (auto f = folder.begin(); f != folder.end(); ++f) {
    if (f->empty()) continue;  // the empty last element of a folder ending in '/'
    if (i == inner.end() || *i != *f) return false;
    ++i;
  }
  return true;
}

}  // namespace appell::model
