#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "ilc/io/atomic_file.h"
#include "ilc/core/errors.h"

namespace fs = std::filesystem;

TEST(InputError, MessageNamesFileLineAndField) {
  ilc::InputError e({"trial.csv", 12, "q_mot_1"}, "not a number: 'abc'");
  EXPECT_STREQ(e.what(), "trial.csv:12: field 'q_mot_1': not a number: 'abc'");
  EXPECT_EQ(e.message(), "not a number: 'abc'");
  EXPECT_EQ(e.location().line, 12u);
}

TEST(InputError, UnknownPartsAreLeftOut) {
  EXPECT_STREQ(ilc::InputError({"", 0, "law.Q"}, "must be >= 0").what(),
               "field 'law.Q': must be >= 0");
  EXPECT_STREQ(ilc::InputError({"a.yaml", 0, ""}, "empty").what(), "a.yaml: empty");
}

TEST(CheckArgument, ThrowsInvalidArgumentWithStreamedMessage) {
  auto check = [](int n) { ILC_CHECK_ARGUMENT(n > 0, "n must be positive, got ", n); };
  EXPECT_NO_THROW(check(1));
  try {
    check(-3);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "n must be positive, got -3");
  }
}

TEST(AtomicFile, WritesWholeFileAndCreatesDirectories) {
  const fs::path dir = fs::temp_directory_path() / "ilc_atomic_test" / "sub";
  fs::remove_all(dir.parent_path());
  ilc::WriteFileAtomically(dir / "out.txt", std::string("hello\n"));
  EXPECT_EQ(ilc::ReadTextFile(dir / "out.txt"), "hello\n");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(AtomicFile, FailedWriterLeavesPreviousContentAndNoTemporary) {
  const fs::path dir = fs::temp_directory_path() / "ilc_atomic_test2";
  fs::remove_all(dir);
  ilc::WriteFileAtomically(dir / "state.json", std::string("{\"j\":1}"));
  EXPECT_THROW(ilc::WriteFileAtomically(dir / "state.json",
                                        [](std::ostream& out) {
                                          out << "{\"j\":";
                                          throw std::runtime_error("solver failed");
                                        }),
               std::runtime_error);
  EXPECT_EQ(ilc::ReadTextFile(dir / "state.json"), "{\"j\":1}");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(AtomicFile, UnreadableFileNamesPath) {
  try {
    ilc::ReadTextFile("/nonexistent/dir/x.csv");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/x.csv"), std::string::npos);
  }
}
