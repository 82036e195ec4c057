// OutputFolder: the target folder is always entirely the previous or
// entirely the new set of files (also when the writer is killed at a random
// point), and a folder that holds an input is refused.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <string>
#include <thread>

#include "ilc/io/atomic_file.h"
#include "ilc/io/output_folder.h"

namespace ilc {
namespace {

namespace fs = std::filesystem;

class OutputFolderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("ilc_output_folder_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }

  std::set<std::string> Names(const fs::path& dir) const {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
    return names;
  }
  int StagingFolders() const {
    int n = 0;
    for (const auto& e : fs::directory_iterator(root_)) {
      if (e.path().filename().string().find(".staging-") != std::string::npos) ++n;
    }
    return n;
  }
  fs::path root_;
};

TEST_F(OutputFolderTest, NewFolderAppearsOnlyAtCommit) {
  const fs::path target = root_ / "out";
  {
    OutputFolder out(target, {});
    WriteFileAtomically(out.Path("a.txt"), "new a");
    EXPECT_FALSE(fs::exists(target));
    out.Commit();
  }
  EXPECT_EQ(Names(target), (std::set<std::string>{"a.txt"}));
  EXPECT_EQ(ReadTextFile(target / "a.txt"), "new a");
  EXPECT_EQ(StagingFolders(), 0);
}

TEST_F(OutputFolderTest, ExistingFolderIsReplacedWhole) {
  const fs::path target = root_ / "out";
  WriteFileAtomically(target / "old.txt", "old");
  WriteFileAtomically(target / "a.txt", "old a");
  {
    OutputFolder out(target, {});
    WriteFileAtomically(out.Path("a.txt"), "new a");
    WriteFileAtomically(out.Path("b.txt"), "new b");
    // Before the swap the target is untouched.
    EXPECT_EQ(Names(target), (std::set<std::string>{"a.txt", "old.txt"}));
    EXPECT_EQ(ReadTextFile(target / "a.txt"), "old a");
    out.Commit();
  }
  EXPECT_EQ(Names(target), (std::set<std::string>{"a.txt", "b.txt"}));
  EXPECT_EQ(ReadTextFile(target / "a.txt"), "new a");
  EXPECT_EQ(StagingFolders(), 0);
}

TEST_F(OutputFolderTest, FailedRunLeavesThePreviousFolder) {
  const fs::path target = root_ / "out";
  WriteFileAtomically(target / "a.txt", "old a");
  try {
    OutputFolder out(target, {});
    WriteFileAtomically(out.Path("a.txt"), "new a");
    throw std::runtime_error("the computation failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(Names(target), (std::set<std::string>{"a.txt"}));
  EXPECT_EQ(ReadTextFile(target / "a.txt"), "old a");
  EXPECT_EQ(StagingFolders(), 0);
}

TEST_F(OutputFolderTest, FolderHoldingAnInputIsRefused) {
  const fs::path target = root_ / "out";
  WriteFileAtomically(target / "config.yaml", "x: 1");
  WriteFileAtomically(root_ / "outside.yaml", "x: 1");
  fs::create_directory_symlink(target, root_ / "link");
  for (const fs::path& input :
       {target / "config.yaml", target / "." / "config.yaml", root_ / "link" / "config.yaml",
        target / "sub" / ".." / "config.yaml", fs::path(target)}) {
    try {
      OutputFolder out(target, {root_ / "outside.yaml", input}, "--out");
      FAIL() << "accepted " << input;
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("--out " + target.string() + " holds the input"), std::string::npos)
          << what;
    }
  }
  // Through the link as the target, too.
  EXPECT_THROW(OutputFolder(root_ / "link", {target / "config.yaml"}), std::invalid_argument);
  EXPECT_NO_THROW(OutputFolder(target, {root_ / "outside.yaml"}));
  EXPECT_EQ(ReadTextFile(target / "config.yaml"), "x: 1");
}

TEST_F(OutputFolderTest, FileAsTargetIsRefused) {
  WriteFileAtomically(root_ / "x.txt", "not a folder");
  try {
    OutputFolder out(root_ / "x.txt", {}, "--out");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("exists and is not a folder"), std::string::npos);
  }
  EXPECT_EQ(ReadTextFile(root_ / "x.txt"), "not a folder");
}

// A child process writes generation after generation of 20 files, each
// holding its generation number, and is killed at a random moment. The
// target must then hold exactly 20 files of one generation.
TEST_F(OutputFolderTest, KilledWriterLeavesOneWholeGeneration) {
  const fs::path target = root_ / "out";
  constexpr int kFiles = 20;
  std::mt19937 random(7);
  std::uniform_int_distribution<int> delay_us(0, 30000);
  int generations_seen = 0;
  for (int run = 0; run < 25; ++run) {
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      try {
        for (int generation = 1;; ++generation) {
          OutputFolder out(target, {});
          std::string content = std::to_string(run);
          content += ':';
          content += std::to_string(generation);
          for (int f = 0; f < kFiles; ++f) {
            std::string name(1, 'f');
            name += std::to_string(f);
            name += ".txt";
            WriteFileAtomically(out.Path(name), content);
          }
          out.Commit();
        }
      } catch (...) {
      }
      ::_exit(1);
    }
    std::this_thread::sleep_for(std::chrono::microseconds(delay_us(random)));
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    if (!fs::exists(target)) continue;  // killed before the first swap of the first run
    const std::set<std::string> names = Names(target);
    ASSERT_EQ(names.size(), static_cast<std::size_t>(kFiles)) << "run " << run;
    std::set<std::string> contents;
    for (const std::string& name : names) contents.insert(ReadTextFile(target / name));
    ASSERT_EQ(contents.size(), 1u) << "run " << run << ": files of different generations";
    ++generations_seen;
  }
  EXPECT_GT(generations_seen, 10);
  // The next run removes what the killed ones left beside the target.
  OutputFolder next(target, {});
  EXPECT_EQ(StagingFolders(), 1);
}

}  // namespace
}  // namespace ilc
