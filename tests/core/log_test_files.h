#pragma once
// Temporary files and error-message checks shared by the log tests.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "ilc/core/errors.h"
#include "ilc/io/log.h"

namespace ilc::testing {

/// A fresh directory under the system's temporary directory, removed at
/// the end of the test.
class TemporaryDirectory {
 public:
  explicit TemporaryDirectory(const std::string& name)
      : path_(std::filesystem::temp_directory_path() / ("ilc_log_test_" + name)) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TemporaryDirectory() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

  /// Writes `text` verbatim to <dir>/<name> and returns the path.
  std::filesystem::path Write(const std::string& name, const std::string& text) const {
    const std::filesystem::path p = path_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }

 private:
  std::filesystem::path path_;
};

/// Passes if `f` throws ilc::InputError whose what() is exactly `expected`.
inline ::testing::AssertionResult ThrowsInputError(const std::function<void()>& f,
                                                   const std::string& expected) {
  try {
    f();
  } catch (const ilc::InputError& e) {
    if (expected == e.what()) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure()
           << "message\n  " << e.what() << "\nexpected\n  " << expected;
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "threw another exception: " << e.what();
  }
  return ::testing::AssertionFailure() << "did not throw";
}

/// Passes if `f` throws std::invalid_argument whose what() is exactly `expected`.
inline ::testing::AssertionResult ThrowsInvalidArgument(const std::function<void()>& f,
                                                        const std::string& expected) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    if (expected == e.what()) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure()
           << "message\n  " << e.what() << "\nexpected\n  " << expected;
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "threw another exception: " << e.what();
  }
  return ::testing::AssertionFailure() << "did not throw";
}

}  // namespace ilc::testing
