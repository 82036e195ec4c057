#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "eigen_compare.h"
#include "ilc/io/atomic_file.h"
#include "ilc/io/config.h"

namespace fs = std::filesystem;
using ilc::ConfigNode;

namespace {

nlohmann::json Summary() {
  Eigen::MatrixXd q(2, 3);
  q << 0.1, 1.0 / 3.0, -2.5e-17, 4.0, 1e300, -0.0;
  nlohmann::json j;
  j["termination"] = "converged";
  j["iterations"] = 12;
  j["cost"] = 0.1 + 0.2;  // not exactly 0.3: round-trip must keep every bit
  j["converged"] = true;
  j["note"] = nullptr;
  j["tricky"] = {"1.5", "true", "null", "a: b", "", "#x", "- y", "line\nbreak", "plain text"};
  j["Q"] = ilc::MatrixToJson(q);
  j["limits"] = ilc::VectorToJson(Eigen::Vector2d(-1.0, 2.0));
  j["nested"] = {{"law", {{"gain", 0.5}, {"order", 4}}}, {"empty_list", nlohmann::json::array()}};
  return j;
}

}  // namespace

TEST(ConfigWrite, YamlRoundTripsBitForBit) {
  const nlohmann::json j = Summary();
  const ConfigNode back = ConfigNode::Parse(ilc::ToYamlString(j), "summary.yaml");
  EXPECT_EQ(back.ToJson(), j) << ilc::ToYamlString(j);
  Eigen::MatrixXd q(2, 3);
  q << 0.1, 1.0 / 3.0, -2.5e-17, 4.0, 1e300, -0.0;
  EXPECT_TRUE(ilc::testing::CompareMatrices(back.Get<Eigen::MatrixXd>("Q"), q, 0.0));
  EXPECT_TRUE(std::signbit(back["Q"].Element(1).Element(2).As<double>()));
  EXPECT_EQ(back.Get<double>("cost"), 0.1 + 0.2);
  EXPECT_EQ(back.Get<std::vector<std::string>>("tricky"),
            j["tricky"].get<std::vector<std::string>>());
}

TEST(ConfigWrite, NonFiniteNumbers) {
  const nlohmann::json j = {{"up", std::numeric_limits<double>::infinity()},
                            {"down", -std::numeric_limits<double>::infinity()},
                            {"bad", std::nan("")}};
  const std::string yaml = ilc::ToYamlString(j);
  const ConfigNode back = ConfigNode::Parse(yaml, "x.yaml");
  EXPECT_EQ(back.Get<double>("up"), std::numeric_limits<double>::infinity());
  EXPECT_EQ(back.Get<double>("down"), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(back["bad"].As<std::string>(), ".nan");  // written, but not accepted as a number

  const fs::path dir = fs::temp_directory_path() / "ilc_config_write_nonfinite";
  fs::remove_all(dir);
  ilc::WriteJson(dir / "x.json", j);
  const ConfigNode json = ConfigNode::LoadFile(dir / "x.json");
  EXPECT_TRUE(json["up"].IsNull());  // JSON has no inf
  fs::remove_all(dir);
}

TEST(ConfigWrite, FilesByExtensionReadBackThroughConfigNode) {
  const fs::path dir = fs::temp_directory_path() / "ilc_config_write_test";
  fs::remove_all(dir);
  const nlohmann::json j = Summary();
  ilc::WriteConfigFile(dir / "s.json", j);
  ilc::WriteConfigFile(dir / "s.yaml", j);
  ilc::WriteConfigFile(dir / "s.yml", j);
  EXPECT_EQ(nlohmann::json::parse(ilc::ReadTextFile(dir / "s.json")), j);
  EXPECT_EQ(ConfigNode::LoadFile(dir / "s.json").ToJson(), j);
  EXPECT_EQ(ConfigNode::LoadFile(dir / "s.yaml").ToJson(), j);
  EXPECT_EQ(ilc::ReadTextFile(dir / "s.yaml"), ilc::ReadTextFile(dir / "s.yml"));
  EXPECT_EQ(ilc::ReadTextFile(dir / "s.json").back(), '\n');
  try {
    ilc::WriteConfigFile(dir / "s.txt", j);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "WriteConfigFile: " + (dir / "s.txt").string() +
                  ": unknown extension '.txt', expected .json, .yaml or .yml");
  }
  EXPECT_FALSE(fs::exists(dir / "s.txt"));
  // Only the three outputs: no temporaries left behind.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 3);
  fs::remove_all(dir);
}

TEST(ConfigWrite, YamlLayoutIsReadable) {
  const nlohmann::json j = {
      {"gain", 0.5}, {"order", 4}, {"Q", {{1.0, 0.0}, {0.0, 1.0}}}, {"name", "1.5"}};
  EXPECT_EQ(ilc::ToYamlString(j),
            "Q:\n"
            "  - [1.0, 0.0]\n"
            "  - [0.0, 1.0]\n"
            "gain: 0.5\n"
            "name: \"1.5\"\n"
            "order: 4\n");
}
