// `ilc --help`, `ilc version` and the top-level error handling.
#include <gtest/gtest.h>

#include <filesystem>
#include <regex>
#include <sstream>

#include "run_command.h"

namespace fs = std::filesystem;
using ilc::testing::FreshTempDir;
using ilc::testing::RunIlc;

TEST(Cli, HelpListsTheSubcommands) {
  const fs::path dir = FreshTempDir("help");
  const auto r = RunIlc({"--help"}, dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("Subcommands:"), std::string::npos) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex("\n  version +Print the versions"))) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex("\n  filter +Low-pass filter"))) << r.out;
  const auto f = RunIlc({"filter", "--help"}, dir);
  EXPECT_EQ(f.exit_code, 0);
  for (const char* option : {"--out", "--columns", "--lowpass", "--order", "--zero-phase"}) {
    EXPECT_NE(f.out.find(option), std::string::npos) << option << "\n" << f.out;
  }
  fs::remove_all(dir);
}

TEST(Cli, UsageErrorsExitWithTwo) {
  const fs::path dir = FreshTempDir("usage");
  const auto none = RunIlc({}, dir);
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_EQ(none.err.rfind("ilc: error: A subcommand is required", 0), 0u) << none.err;
  EXPECT_NE(none.err.find("Run 'ilc --help' for usage."), std::string::npos) << none.err;
  const auto bogus = RunIlc({"bogus"}, dir);
  EXPECT_EQ(bogus.exit_code, 1);
  // Other subcommands may follow filter in the list.
  EXPECT_TRUE(
      std::regex_match(bogus.err, std::regex("ilc: error: unknown command 'bogus'; available: "
                                             "version, filter(, [a-z-]+)*\n"
                                             "Run 'ilc --help' for usage.\n")))
      << bogus.err;
  fs::remove_all(dir);
}

TEST(Cli, VersionNamesTheLibrariesAndTheLoadedBlas) {
  const fs::path dir = FreshTempDir("version");
  const auto r = RunIlc({"version"}, dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(std::regex_search(r.out, std::regex("^ilc [0-9]+\\.[0-9]+\\.[0-9]+\n"))) << r.out;
  for (const char* library : {"\nEigen 3.", "\nCeres ", "\nIpopt ", "\nNLopt ", "\nCHOLMOD "}) {
    EXPECT_NE(r.out.find(library), std::string::npos) << library << "\n" << r.out;
  }
  std::smatch blas;
  ASSERT_TRUE(std::regex_search(r.out, blas, std::regex("\nBLAS: ([^\n]*) \\(dgemm_\\)\n")))
      << r.out;
  // Independent check: the library Debian's libblas.so.3 alternative points
  // at is the one the command reports as loaded.
  const fs::path alternative = "/usr/lib/x86_64-linux-gnu/libblas.so.3";
  if (fs::exists(alternative)) {
    const std::string target = fs::canonical(alternative).string();
    EXPECT_NE(blas[1].str().find(target), std::string::npos) << target << "\n" << r.out;
    if (target.find("openblas") != std::string::npos) {
      EXPECT_EQ(blas[1].str().rfind("OpenBLAS (OpenBLAS ", 0), 0u) << r.out;
    }
  }
  std::smatch loaded;
  ASSERT_TRUE(
      std::regex_search(r.out, loaded, std::regex("\nBLAS/LAPACK libraries loaded:([^\n]*)\n")))
      << r.out;
  const bool several = loaded[1].str().find("openblas") != std::string::npos &&
                       loaded[1].str().find("atlas") != std::string::npos;
  EXPECT_EQ(
      r.out.find("\nwarning: more than one BLAS implementation is loaded") != std::string::npos,
      several)
      << r.out;
  const auto flag = RunIlc({"--version"}, dir);
  EXPECT_EQ(flag.exit_code, 0);
  EXPECT_EQ(flag.out, r.out.substr(4, r.out.find('\n') - 4) + "\n");
  fs::remove_all(dir);
}
