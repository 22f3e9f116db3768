// The test process's own folder for the files its tests write.
#pragma once

#include <filesystem>

namespace appell::test {

// <system temp folder>/appell-test-<pid>, made at the first call. It is removed with all it
// holds when the process ends, unless a test failed: then it stays for the files a failure
// names (a render's actual and diff images, a request to rerun).
const std::filesystem::path& scratchDirectory();

}  // namespace appell::test
