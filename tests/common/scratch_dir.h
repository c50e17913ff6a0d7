// Scratch folders for tests. CTest runs every test case in its own process, several at
// once, so a fixed path under the temp dir shared by two cases of one suite is a race:
// one case's set-up deletes what the other is reading. Every folder made here lives under
// a root of this process alone, emptied when the process exits (set
// RADARPLACE_KEEP_TEST_FILES=1 to keep it for a look after a failure).
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace radarplace::testing_util {

// This process's root: <test temp dir>/radarplace-test-<pid>.
inline const std::string& ProcessScratchRoot() {
  struct Root {
    std::string path = ::testing::TempDir() + "/radarplace-test-" + std::to_string(::getpid());
    Root() {
      std::filesystem::remove_all(path);
      std::filesystem::create_directories(path);
    }
    ~Root() {
      const char* keep = std::getenv("RADARPLACE_KEEP_TEST_FILES");
      std::error_code ignored;
      if (keep == nullptr || std::string(keep) != "1") std::filesystem::remove_all(path, ignored);
    }
  };
  static const Root root;
  return root.path;
}

// ROOT/name, empty and existing.
inline std::string ScratchDir(const std::string& name) {
  const std::string dir = ProcessScratchRoot() + "/" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// ROOT/name for a file or folder the code under test creates itself; nothing is there.
inline std::string ScratchPath(const std::string& name) {
  const std::string path = ProcessScratchRoot() + "/" + name;
  std::filesystem::remove_all(path);
  return path;
}

}  // namespace radarplace::testing_util
