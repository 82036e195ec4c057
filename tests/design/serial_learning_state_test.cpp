// The learning state file (ilc::core module learning_state; kept here
// because tests/core/CMakeLists.txt derives the module from the file name
// up to the first underscore): exact round trip, initial state, design
// mismatch messages and errors that name the file, line and field.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "eigen_compare.h"
#include "ilc/core/errors.h"
#include "ilc/io/learning_state.h"

namespace ilc {
namespace {

namespace fs = std::filesystem;

class LearningStateFormat : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ilc_learning_state_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path Write(const std::string& name, const std::string& text) const {
    const fs::path path = dir_ / name;
    std::ofstream(path) << text;
    return path;
  }

  static LearningDesignKey Key() {
    return LearningDesignKey{"lcd_serial", "00ff", 1e-3, 4, {"joint1", "joint2"}};
  }

  // Expects ReadLearningState(path) to throw InputError whose what() has `part`.
  static void ExpectError(const fs::path& path, const std::string& part) {
    try {
      ReadLearningState(path);
      ADD_FAILURE() << "expected InputError containing: " << part;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos)
          << "message: " << e.what() << "\nexpected to contain: " << part;
    }
  }

  fs::path dir_;
};

TEST_F(LearningStateFormat, RoundTripIsExact) {
  LearningState state = LearningState::Initial(Key());
  state.iteration = 7;
  state.corrections << 0.1, -1.0 / 3.0, 2e-300, 1e300, -0.0, 5.0, 1.0 / 7.0, -2.5e-7;
  state.history.push_back({6, {{"joint1", 0.002}, {"joint2", 1.0 / 3.0}},
                           {{"joint1", 0.009}, {"joint2", 0.5}}, "trial_6.csv", {}});
  const fs::path path = dir_ / "sub" / "state.json";
  WriteLearningState(path, state);
  const LearningState back = ReadLearningState(path);
  EXPECT_EQ(back.iteration, 7);
  EXPECT_EQ(back.design.name, "lcd_serial");
  EXPECT_EQ(back.design.fingerprint, "00ff");
  EXPECT_EQ(back.design.sample_time, 1e-3);
  EXPECT_EQ(back.design.samples, 4);
  EXPECT_EQ(back.design.channels, Key().channels);
  EXPECT_TRUE(testing::CompareMatrices(back.corrections, state.corrections, 0.0));
  ASSERT_EQ(back.history.size(), 1u);
  EXPECT_EQ(back.history[0].iteration, 6);
  EXPECT_EQ(back.history[0].error_rms.at("joint2"), 1.0 / 3.0);
  EXPECT_EQ(back.history[0].error_peak_to_peak.at("joint1"), 0.009);
  EXPECT_EQ(back.history[0].log, "trial_6.csv");
  EXPECT_EQ(DescribeMismatch(Key(), back.design), "");
}

TEST_F(LearningStateFormat, InitialStateIsZero) {
  const LearningState state = LearningState::Initial(Key());
  EXPECT_EQ(state.iteration, 0);
  EXPECT_TRUE(testing::CompareMatrices(state.corrections, Eigen::MatrixXd::Zero(4, 2), 0.0));
  EXPECT_TRUE(state.history.empty());
  LearningDesignKey bad = Key();
  bad.channels = {"joint1", "joint1"};
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_EQ(why, "design.channels: channel 'joint1' is named twice");
  EXPECT_THROW(LearningState::Initial(bad), std::invalid_argument);
}

TEST_F(LearningStateFormat, MismatchNamesWhatDiffers) {
  LearningDesignKey other = Key();
  other.samples = 5;
  other.sample_time = 2e-3;
  other.channels = {"joint1"};
  other.fingerprint = "1234";
  EXPECT_EQ(DescribeMismatch(Key(), other),
            "sample time 0.002 s, expected 0.001 s; samples 5, expected 4; channels [joint1], "
            "expected [joint1, joint2]; fingerprint 1234, expected 00ff (the design file "
            "changed)");
  other = Key();
  other.fingerprint = "";
  EXPECT_EQ(DescribeMismatch(Key(), other), "");
}

const char* kHeader = R"({
  "format": "ilc-learning-state",
  "version": 1,
  "iteration": 2,
  "design": {
    "name": "x",
    "fingerprint": "",
    "sample_time_s": 0.001,
    "samples": 3,
    "channels": ["a", "b"]
  },
)";

TEST_F(LearningStateFormat, BadFilesNameFileLineAndField) {
  ExpectError(dir_ / "missing.json", "missing.json: cannot read file");
  ExpectError(Write("short.json", std::string(kHeader) + R"(  "corrections": {
    "a": [1, 2, 3],
    "b": [1, 2]
  }
})"),
              "short.json:14: field 'corrections.b': 2 samples, expected 3 (design.samples)");
  ExpectError(Write("nochannel.json", std::string(kHeader) + R"(  "corrections": {
    "a": [1, 2, 3]
  }
})"),
              "missing required key 'corrections.b'");
  ExpectError(Write("extra.json", std::string(kHeader) + R"(  "corrections": {
    "a": [1, 2, 3], "b": [1, 2, 3], "c": [0, 0, 0]
  }
})"),
              "unknown key 'corrections.c'");
  ExpectError(Write("text.json", std::string(kHeader) + R"(  "corrections": {
    "a": [1, "x", 3], "b": [1, 2, 3]
  }
})"),
              "field 'corrections.a[1]': expected a number");
  ExpectError(Write("format.json", R"({"format": "something", "version": 1})"),
              "field 'format': expected \"ilc-learning-state\", got \"something\"");
  std::string samples(kHeader);
  samples.replace(samples.find("\"samples\": 3"), 12, "\"samples\": 0");
  ExpectError(Write("zero.json", samples + R"(  "corrections": {"a": [], "b": []}
})"),
              "zero.json:9: field 'design.samples': must be > 0");
}

}  // namespace
}  // namespace ilc
