#include "support/scratch.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <string>
#include <system_error>

namespace appell::test {
namespace {

struct ScratchFolder {
  std::filesystem::path path;
  ScratchFolder()
      : path(std::filesystem::temp_directory_path() / ("appell-test-" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(path);
  }
  ~ScratchFolder() {
    if (!::testing::UnitTest::GetInstance()->Passed()) return;
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
  }
};

}  // namespace

const std::filesystem::path& scratchDirectory() {
  static const ScratchFolder folder;
  return folder.path;
}

}  // namespace appell::test
