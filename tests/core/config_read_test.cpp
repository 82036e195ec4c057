#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "eigen_compare.h"
#include "ilc/io/config.h"

namespace fs = std::filesystem;
using ilc::ConfigNode;
using ilc::InputError;

namespace {

// Runs `f`, expects an InputError and returns its what().
template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("wrong exception type: ") + e.what();
  }
  return "no exception";
}

const char* kFilterYaml =
    "# a Q filter\n"                   // 1
    "law:\n"                           // 2
    "  gain: 0.5\n"                    // 3
    "  order: 4\n"                     // 4
    "  cutoff_hz: 12.5\n"              // 5
    "  zero_phase: true\n"             // 6
    "  name: \"q filter\"\n"           // 7
    "  weights: [1, 2.5, -3e-2]\n"     // 8
    "  taps:\n"                        // 9
    "    - 3\n"                        // 10
    "    - -7\n"                       // 11
    "  columns: [q_mot_1, q_mot_2]\n"  // 12
    "  Q: [[1, 2, 3],\n"               // 13
    "      [4, 5, 6]]\n"               // 14
    "  empty:\n"                       // 15
    "  text_number: \"1.5\"\n"         // 16
    "  limit: -.inf\n"                 // 17
    "  mode: zero-phase\n";            // 18

}  // namespace

TEST(ConfigRead, ScalarsListsAndMatrices) {
  const ConfigNode root = ConfigNode::Parse(kFilterYaml, "filter.yaml");
  const ConfigNode law = root["law"];
  EXPECT_EQ(law.path(), "law");
  EXPECT_EQ(law.line(), 3u);  // the map starts at its first key
  EXPECT_DOUBLE_EQ(law.Get<double>("gain"), 0.5);
  EXPECT_EQ(law.Get<int>("order"), 4);
  EXPECT_DOUBLE_EQ(law["order"].As<double>(), 4.0);  // an integer is a number
  EXPECT_TRUE(law.Get<bool>("zero_phase"));
  EXPECT_EQ(law.Get<std::string>("name"), "q filter");
  EXPECT_EQ(law.Get<std::string>("text_number"), "1.5");
  EXPECT_EQ(law["limit"].As<double>(), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(law.Get<std::vector<double>>("weights"), (std::vector<double>{1.0, 2.5, -0.03}));
  EXPECT_EQ(law.Get<std::vector<int>>("taps"), (std::vector<int>{3, -7}));
  EXPECT_EQ(law.Get<std::vector<std::string>>("columns"),
            (std::vector<std::string>{"q_mot_1", "q_mot_2"}));
  Eigen::VectorXd w_expected(3);
  w_expected << 1.0, 2.5, -0.03;
  EXPECT_TRUE(ilc::testing::CompareMatrices(law.Get<Eigen::VectorXd>("weights"), w_expected, 0.0));
  Eigen::MatrixXd q_expected(2, 3);
  q_expected << 1, 2, 3, 4, 5, 6;
  EXPECT_TRUE(ilc::testing::CompareMatrices(law.Get<Eigen::MatrixXd>("Q"), q_expected, 0.0));
  EXPECT_TRUE(law["empty"].IsNull());
  EXPECT_EQ(law["empty"].line(), 15u);
  EXPECT_EQ(law["Q"].Element(1).Element(2).path(), "law.Q[1][2]");
  EXPECT_EQ(law["Q"].Element(1).Element(2).line(), 14u);
  EXPECT_EQ(law["taps"].Element(1).line(), 11u);
  EXPECT_EQ(law["taps"].Element(1).column(), 7u);
  EXPECT_EQ(law.size(), 13u);
  EXPECT_EQ(law.Keys().front(), "gain");
  EXPECT_EQ(law.Keys().back(), "mode");
}

TEST(ConfigRead, OptionalKeysUseFallbackOnlyWhenAbsent) {
  const ConfigNode law = ConfigNode::Parse(kFilterYaml, "filter.yaml")["law"];
  EXPECT_TRUE(law.Has("gain"));
  EXPECT_TRUE(law.Has("empty"));
  EXPECT_FALSE(law.Has("missing"));
  EXPECT_DOUBLE_EQ(law.Get("missing", 7.25), 7.25);
  EXPECT_DOUBLE_EQ(law.Get("gain", 7.25), 0.5);
  EXPECT_EQ(law.Get("missing", "causal"), "causal");
  EXPECT_EQ(law.Get("missing", std::vector<int>{1, 2}), (std::vector<int>{1, 2}));
  EXPECT_EQ(ErrorOf([&] { law.Get("empty", 1.0); }),
            "filter.yaml:15: field 'law.empty': expected a number, got an empty value (null)");
  // Has() on a non-map is false, not an error.
  EXPECT_FALSE(law["gain"].Has("x"));
  EXPECT_FALSE(ConfigNode().Has("x"));
}

TEST(ConfigRead, RangeChoiceAndPositive) {
  const ConfigNode law = ConfigNode::Parse(kFilterYaml, "filter.yaml")["law"];
  EXPECT_DOUBLE_EQ(law.GetInRange("gain", 0.0, 1.0), 0.5);
  EXPECT_EQ(law.GetInRange("order", 1, 8), 4);
  EXPECT_EQ(law.GetInRange("missing", 1, 8, 2), 2);
  EXPECT_DOUBLE_EQ(law.GetPositive<double>("cutoff_hz"), 12.5);
  EXPECT_DOUBLE_EQ(law.GetPositive("missing", 3.0), 3.0);
  EXPECT_EQ(ErrorOf([&] { law.GetInRange("gain", 0.75, 1.0); }),
            "filter.yaml:3: field 'law.gain': must be in [0.75, 1], got 0.5");
  EXPECT_EQ(ErrorOf([&] { law.GetInRange("order", 5, 8); }),
            "filter.yaml:4: field 'law.order': must be in [5, 8], got 4");
  EXPECT_EQ(ErrorOf([&] { law["taps"].Element(1).AsPositive<int>(); }),
            "filter.yaml:11: field 'law.taps[1]': must be > 0, got -7");
  EXPECT_EQ(ErrorOf([&] { law.GetInRange("limit", -1.0, 1.0); }),
            "filter.yaml:17: field 'law.limit': must be in [-1, 1], got -.inf");
  EXPECT_EQ(law.GetChoice("name", {"causal", "q filter"}), "q filter");
  EXPECT_EQ(law.GetChoice("missing", {"causal", "zero_phase"}, "causal"), "causal");
  EXPECT_EQ(ErrorOf([&] {
              law.GetChoice("mode", {"causal", "zero_phase"});
            }),
            "filter.yaml:18: field 'law.mode': expected one of: causal, zero_phase; got "
            "'zero-phase'");
}

TEST(ConfigRead, TypeErrorsNameFieldLineAndExpectedType) {
  const ConfigNode law = ConfigNode::Parse(kFilterYaml, "filter.yaml")["law"];
  EXPECT_EQ(ErrorOf([&] { law.Get<double>("name"); }),
            "filter.yaml:7: field 'law.name': expected a number, got string \"q filter\"");
  EXPECT_EQ(ErrorOf([&] { law.Get<double>("text_number"); }),
            "filter.yaml:16: field 'law.text_number': expected a number, got string \"1.5\"");
  EXPECT_EQ(ErrorOf([&] { law.Get<int>("gain"); }),
            "filter.yaml:3: field 'law.gain': expected an integer, got '0.5'");
  EXPECT_EQ(ErrorOf([&] { law.Get<bool>("order"); }),
            "filter.yaml:4: field 'law.order': expected true or false, got '4'");
  EXPECT_EQ(ErrorOf([&] { law.Get<std::string>("weights"); }),
            "filter.yaml:8: field 'law.weights': expected a string, got a list");
  EXPECT_EQ(ErrorOf([&] { law.Get<std::vector<double>>("gain"); }),
            "filter.yaml:3: field 'law.gain': expected a list of numbers, got '0.5'");
  EXPECT_EQ(ErrorOf([&] { law.Get<std::vector<int>>("weights"); }),
            "filter.yaml:8: field 'law.weights[1]': expected an integer, got '2.5'");
  EXPECT_EQ(ErrorOf([&] { law.Get<std::vector<double>>("columns"); }),
            "filter.yaml:12: field 'law.columns[0]': expected a number, got 'q_mot_1'");
  EXPECT_EQ(ErrorOf([&] { law.Get<Eigen::MatrixXd>("weights"); }),
            "filter.yaml:8: field 'law.weights[0]': expected a matrix row as a list of numbers, "
            "got '1' (write a matrix as a list of rows, e.g. [[1, 0], [0, 1]])");
  EXPECT_EQ(ErrorOf([&] { law["gain"]["x"]; }),
            "filter.yaml:3: field 'law.gain': expected a map of key: value pairs (looking for "
            "key 'x'), got '0.5'");
  EXPECT_EQ(ErrorOf([&] { law["taps"].Element(2); }),
            "filter.yaml:10: field 'law.taps': expected at least 3 elements, got 2");
}

TEST(ConfigRead, NumbersAreStrict) {
  const ConfigNode c = ConfigNode::Parse(
      "a: 0x10\nb: 1_000\nc: .nan\nd: inf\ne: 3000000000\nf: 1.5e3\ng: yes\nh: +2\ni: -inf\n",
      "n.yaml");
  EXPECT_EQ(ErrorOf([&] { c.Get<int>("a"); }),
            "n.yaml:1: field 'a': expected an integer, got '0x10'");
  EXPECT_EQ(ErrorOf([&] { c.Get<double>("b"); }),
            "n.yaml:2: field 'b': expected a number, got '1_000'");
  EXPECT_EQ(ErrorOf([&] { c.Get<double>("c"); }),
            "n.yaml:3: field 'c': expected a number, got '.nan'");
  EXPECT_EQ(ErrorOf([&] { c.Get<double>("d"); }),
            "n.yaml:4: field 'd': expected a number, got 'inf'");
  EXPECT_EQ(ErrorOf([&] { c.Get<int>("e"); }),
            "n.yaml:5: field 'e': expected an integer, got '3000000000'");
  EXPECT_DOUBLE_EQ(c.Get<double>("e"), 3e9);
  EXPECT_DOUBLE_EQ(c.Get<double>("f"), 1500.0);
  EXPECT_EQ(ErrorOf([&] { c.Get<bool>("g"); }),
            "n.yaml:7: field 'g': expected true or false, got 'yes'");
  EXPECT_EQ(c.Get<int>("h"), 2);
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("x: +-1", "p.yaml").Get<double>("x"); }),
            "p.yaml:1: field 'x': expected a number, got '+-1'");
  EXPECT_EQ(ErrorOf([&] { c.Get<double>("i"); }),
            "n.yaml:9: field 'i': expected a number, got '-inf'");
}

TEST(ConfigRead, MissingAndUnknownKeys) {
  const ConfigNode root = ConfigNode::Parse(kFilterYaml, "filter.yaml");
  EXPECT_EQ(ErrorOf([&] { root["law"]["P"]; }), "filter.yaml:3: missing required key 'law.P'");
  EXPECT_EQ(ErrorOf([&] { root["robot"]; }), "filter.yaml:2: missing required key 'robot'");
  const ConfigNode typo =
      ConfigNode::Parse("filter:\n  gain: 1\n  cutoff_hz: 3\n  gian: 2\n", "f.yaml")["filter"];
  EXPECT_EQ(ErrorOf([&] {
              typo.RequireOnlyKeys({"gain", "cutoff_hz", "order"});
            }),
            "f.yaml:4: unknown key 'filter.gian' (did you mean 'gain'?); expected one of: gain, "
            "cutoff_hz, order");
  const ConfigNode far = ConfigNode::Parse("speed: 1\n", "g.yaml");
  EXPECT_EQ(ErrorOf([&] {
              far.RequireOnlyKeys({"gain", "cutoff_hz"});
            }),
            "g.yaml:1: unknown key 'speed'; expected one of: gain, cutoff_hz");
  EXPECT_NO_THROW(typo.RequireOnlyKeys({"gain", "cutoff_hz", "gian"}));
  EXPECT_NO_THROW(typo.RequireOnlyKeys(std::vector<std::string>{"gain", "cutoff_hz", "gian"}));
}

TEST(ConfigRead, MatrixShapeErrors) {
  const ConfigNode c = ConfigNode::Parse("A:\n  - [1, 2]\n  - [3]\nB: []\nC: 5\n", "m.yaml");
  EXPECT_EQ(ErrorOf([&] { c.Get<Eigen::MatrixXd>("A"); }),
            "m.yaml:3: field 'A[1]': row 1 has 1 entries, expected 2 as row 0");
  EXPECT_EQ(c.Get<Eigen::MatrixXd>("B").size(), 0);
  EXPECT_EQ(ErrorOf([&] { c.Get<Eigen::MatrixXd>("C"); }),
            "m.yaml:5: field 'C': expected a matrix as a list of rows, e.g. [[1, 0], [0, 1]], "
            "got '5'");
}

TEST(ConfigRead, SyntaxAndStructureErrors) {
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("a: [1, 2\nb: 3\n", "s.yaml"); }),
            "s.yaml:2: YAML syntax error at column 2: did not find expected ',' or ']' (while "
            "parsing a flow sequence from line 1, column 4)");
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("a: 1\n  b: 2\n", "s.yaml"); }),
            "s.yaml:2: YAML syntax error at column 4: mapping values are not allowed in this "
            "context");
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("gain: 1\norder: 2\ngain: 3\n", "d.yaml"); }),
            "d.yaml:3: duplicate key 'gain' (first at line 1)");
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("a: 1\n---\nb: 2\n", "t.yaml"); }),
            "t.yaml: expected one YAML document, found 2 (separated by '---')");
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("&x [*x]\n", "r.yaml"); }).substr(0, 46),
            "r.yaml:1: document nested deeper than 64 level");
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("", "e.yaml")["a"]; }),
            "e.yaml:1: expected a map of key: value pairs, got an empty value (null)");
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("[1, 2]", "l.yaml").RequireOnlyKeys({"a"}); }),
            "l.yaml:1: expected a map of key: value pairs, got a list");
}

TEST(ConfigRead, JsonGoesThroughTheSameApi) {
  const std::string json =
      "{\n"
      "\t\"law\": {\n"
      "\t\t\"gain\": 0.5,\n"
      "\t\t\"order\":4,\n"
      "\t\t\"Q\": [[1, 2], [3, 4]],\n"
      "\t\t\"name\": \"3\",\n"
      "\t\t\"on\": false,\n"
      "\t\t\"nothing\": null\n"
      "\t}\n"
      "}\n";
  const ConfigNode law = ConfigNode::Parse(json, "p.json")["law"];
  EXPECT_DOUBLE_EQ(law.Get<double>("gain"), 0.5);
  EXPECT_EQ(law.Get<int>("order"), 4);
  EXPECT_FALSE(law.Get<bool>("on"));
  EXPECT_TRUE(law["nothing"].IsNull());
  Eigen::MatrixXd q(2, 2);
  q << 1, 2, 3, 4;
  EXPECT_TRUE(ilc::testing::CompareMatrices(law.Get<Eigen::MatrixXd>("Q"), q, 0.0));
  EXPECT_EQ(ErrorOf([&] { law.Get<int>("name"); }),
            "p.json:6: field 'law.name': expected an integer, got string \"3\"");
  EXPECT_EQ(ErrorOf([&] {
              law.RequireOnlyKeys({"gain", "order", "Q", "name", "on"});
            }),
            "p.json:8: unknown key 'law.nothing'; expected one of: gain, order, Q, name, on");
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("{\"a\": 1,\n \"b\": [1, 2}\n", "bad.json"); }),
            "bad.json:2: YAML syntax error at column 12: did not find expected ',' or ']' (while "
            "parsing a flow sequence from line 2, column 7)");
}

TEST(ConfigRead, LoadFileAndRelativePaths) {
  const fs::path dir = fs::temp_directory_path() / "ilc_config_read_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    std::ofstream out(dir / "run.yaml");
    out << "log: trial_3.csv\nabsolute: /data/x.mat\nempty: \"\"\n";
  }
  const ConfigNode run = ConfigNode::LoadFile(dir / "run.yaml");
  EXPECT_EQ(run.file(), (dir / "run.yaml").string());
  EXPECT_EQ(run["log"].AsPath(), dir / "trial_3.csv");
  EXPECT_EQ(run["absolute"].AsPath(), fs::path("/data/x.mat"));
  EXPECT_EQ(
      ErrorOf([&] { run["empty"].AsPath(); }),
      (dir / "run.yaml").string() + ":3: field 'empty': expected a file path, got an empty string");
  EXPECT_EQ(ErrorOf([&] { ConfigNode::LoadFile(dir / "none.yaml"); }),
            (dir / "none.yaml").string() + ": cannot read file: no such file");
  EXPECT_EQ(ErrorOf([&] { ConfigNode::LoadFile(dir); }),
            dir.string() + ": cannot read file: is a directory");
  fs::remove_all(dir);
}

TEST(ConfigRead, ErrorHelperAndToJson) {
  const ConfigNode law = ConfigNode::Parse(kFilterYaml, "filter.yaml")["law"];
  const InputError e = law["Q"].Error("must be square");
  EXPECT_STREQ(e.what(), "filter.yaml:13: field 'law.Q': must be square");
  EXPECT_EQ(e.location().line, 13u);
  EXPECT_EQ(e.location().field, "law.Q");
  const nlohmann::json j = law.ToJson();
  EXPECT_EQ(j["order"], 4);
  EXPECT_EQ(j["gain"], 0.5);
  EXPECT_EQ(j["text_number"], "1.5");
  EXPECT_EQ(j["zero_phase"], true);
  EXPECT_TRUE(j["empty"].is_null());
  EXPECT_EQ(j["Q"][1][2], 6);
}

TEST(ConfigRead, ListsOfMapsAndKinds) {
  const ConfigNode root = ConfigNode::Parse(
      "joints:\n"
      "  - name: j1\n"
      "    gear_ratio: 101\n"
      "  - name: j2\n"
      "    gear_ratio: 81.5\n",
      "robot.yaml");
  const std::vector<ConfigNode> joints = root["joints"].Elements();
  ASSERT_EQ(joints.size(), 2u);
  EXPECT_EQ(root.kind(), ConfigNode::Kind::kMap);
  EXPECT_EQ(root["joints"].kind(), ConfigNode::Kind::kSequence);
  EXPECT_EQ(joints[1]["name"].kind(), ConfigNode::Kind::kScalar);
  EXPECT_EQ(joints[1].path(), "joints[1]");
  EXPECT_EQ(joints[1].line(), 4u);
  EXPECT_DOUBLE_EQ(joints[1].Get<double>("gear_ratio"), 81.5);
  EXPECT_EQ(ErrorOf([&] { joints[1].Get<int>("gear_ratio"); }),
            "robot.yaml:5: field 'joints[1].gear_ratio': expected an integer, got '81.5'");
  EXPECT_EQ(ErrorOf([&] { joints[0].RequireOnlyKeys({"name"}); }),
            "robot.yaml:3: unknown key 'joints[0].gear_ratio'; expected one of: name");
  EXPECT_EQ(ErrorOf([&] { root["joints"].Keys(); }),
            "robot.yaml:2: field 'joints': expected a map of key: value pairs, got a list");
}

// Found by fuzz/fuzz_config.cpp: `, "pla` and NUL bytes made yaml-cpp loop
// forever (on the leading ','). Text with a NUL byte, which YAML does not
// allow, is refused at once, naming its line and column.
TEST(ConfigRead, NulBytesAreRefusedWithLineAndColumn) {
  const fs::path p = fs::path(ILC_TEST_DATA_DIR) / "config_fuzz_nul.yaml";
  try {
    ConfigNode::LoadFile(p);
    FAIL() << "a file with NUL bytes parsed";
  } catch (const InputError& e) {
    // The input: `, "pla` then NULs, on line 1.
    EXPECT_EQ(std::string(e.what()),
              p.string() + ":1: NUL byte at column 7: not a text file (YAML or JSON expected)");
  }
  try {
    ConfigNode::Parse(std::string("a: 1\nb: \"x\0y\"\n", 14), "c.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "c.yaml:2: NUL byte at column 6: not a text file (YAML or "
                                     "JSON expected)");
  }
}

// Found by fuzz/fuzz_config.cpp: yaml-cpp 0.7 looped forever on a ',' where the
// root starts or after a root flow collection or quoted scalar. Refused
// with line and column; the same characters inside a document still parse.
TEST(ConfigRead, CommaAfterTheRootIsASyntaxErrorNotAHang) {
  const std::string tail = ": ',' outside a flow collection ([...] or {...})";
  const std::pair<const char*, const char*> cases[] = {
      {", x\n", "c.yaml:1: YAML syntax error at column 1"},
      {"[1, 2], 3\n", "c.yaml:1: YAML syntax error at column 7"},
      {"# note\n'q', 1\n", "c.yaml:2: YAML syntax error at column 4"},
      {"a: 1\n---\n  , x\n", "c.yaml:3: YAML syntax error at column 3"},
  };
  for (const auto& [text, expected] : cases) {
    try {
      ConfigNode::Parse(text, "c.yaml");
      ADD_FAILURE() << text;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), std::string(expected) + tail) << text;
    }
  }
  try {
    ConfigNode::Parse("\"\"t\n,\n", "c.yaml");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "c.yaml:1: YAML syntax error at column 3: text after the "
                                     "document's value");
  }
  const ConfigNode ok = ConfigNode::Parse("a: {b: \"x, y]\", c: [1, 2]}\n\"q\": 3\n", "c.yaml");
  EXPECT_EQ(ok["a"].Get<std::string>("b"), "x, y]");
  EXPECT_EQ(ok.Get<int>("q"), 3);
}

TEST(ConfigRead, OverlongValuesAreRefusedAtTheirKey) {
  // A 10 MB name: refused before the YAML parser reads it, with its line,
  // key and exact length; the limit itself passes.
  const std::string big(10'000'000, 'x');
  const std::string text = "trials: 3\nname: " + big + "\nplant: {Ts: 0.1}\n";
  EXPECT_EQ(ErrorOf([&] { ConfigNode::Parse(text, "big.yaml"); }),
            "big.yaml:2: field 'name': a value of 10000000 characters, more than the 4096 a "
            "configuration key or value may hold");
  EXPECT_EQ(ErrorOf([&] { ConfigNode::Parse("name: \"" + big + "\"\n", "q.yaml"); }),
            "q.yaml:1: field 'name': a value of 10000000 characters, more than the 4096 a "
            "configuration key or value may hold");
  const std::string at_limit(ConfigNode::kMaxScalarLength, 'y');
  EXPECT_EQ(ConfigNode::Parse("name: " + at_limit + "\n", "ok.yaml").Get<std::string>("name"),
            at_limit);
  // A long value with commas in it (one quoted string) gets past the text
  // scan and is refused after parsing, at its nested key.
  std::string commas;
  for (int i = 0; i < 1000; ++i) commas += "ab, ";  // 4000 characters
  commas += std::string(200, 'z');                   // 4200
  EXPECT_EQ(ErrorOf([&] {
              ConfigNode::Parse("law:\n  type: pd\n  note: \"" + commas + "\"\n", "n.yaml");
            }),
            "n.yaml:3: field 'law.note': a value of 4200 characters, more than the 4096 a "
            "configuration key or value may hold");
  // So is a long key (an explicit one: YAML caps implicit keys at 1024).
  EXPECT_EQ(ErrorOf([&] { ConfigNode::Parse("? \"" + commas + "\"\n: 1\n", "k.yaml"); }),
            "k.yaml:1: a key of 4200 characters, more than the 4096 a configuration key or "
            "value may hold");
}

TEST(ConfigRead, TextThatIsNotUtf8IsRefusedWithLineAndColumn) {
  // "name: caf\xe9" in Latin-1: 0xE9 starts a 3-byte sequence that ends.
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("trials: 3\nname: caf\xe9\n", "latin1.yaml"); }),
            "latin1.yaml:2: byte 0xE9 at column 10 is not UTF-8 text (save the file as UTF-8)");
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("a: 1\n\xff\xfe", "bom.yaml"); }),
            "bom.yaml:2: byte 0xFF at column 1 is not UTF-8 text (save the file as UTF-8)");
  // An overlong '/' (0xC0 0xAF) and a UTF-16 surrogate (0xED 0xA0 0x80).
  EXPECT_THAT(ErrorOf([] { ConfigNode::Parse("a: \xc0\xaf\n", "o.yaml"); }),
              ::testing::HasSubstr("o.yaml:1: byte 0xC0 at column 4"));
  EXPECT_THAT(ErrorOf([] { ConfigNode::Parse("a: \xed\xa0\x80\n", "s.yaml"); }),
              ::testing::HasSubstr("s.yaml:1: byte 0xED at column 4"));
  // UTF-8 of 2, 3 and 4 bytes reads back unchanged.
  const std::string text = "name: caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x99\x82\n";
  EXPECT_EQ(ConfigNode::Parse(text, "ok.yaml").Get<std::string>("name"),
            "caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x99\x82");
}

TEST(ConfigRead, CommaAfterARootAnchorOrAliasIsASyntaxErrorNotAHang) {
  // Found by the configuration fuzzer: yaml-cpp 0.7 looped forever on these
  // (an anchor named '"', then ",a"); refused with line and column (an
  // anchor's name is letters, digits, '-' and '_').
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("&\",a\t", "f.yaml"); }),
            "f.yaml:1: YAML syntax error at column 2: did not find expected alphabetic or numeric "
            "character (while scanning an anchor from line 1, column 1)");
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("!t , 1", "t.yaml"); }),
            "t.yaml:1: YAML syntax error at column 4: ',' outside a flow collection ([...] or "
            "{...})");
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("*a, 1", "a.yaml"); }),
            "a.yaml:1: YAML syntax error at column 1: alias '*a' names no anchor '&a' before it");
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("&a 1\n---\n*a\n", "a.yaml"); }),
            "a.yaml:3: YAML syntax error at column 1: alias '*a' names no anchor '&a' before it");
  // An anchor, a plain value, a line that starts with ',' (also found by
  // the fuzzer; yaml-cpp looped on them): valid YAML, one plain scalar
  // folded over its lines (YAML 1.2, section 7.3.3), read as such.
  EXPECT_EQ(ConfigNode::Parse("&l\tf = 0.5\n---*\n,\t", "d.yaml").As<std::string>(),
            "f = 0.5 ---* ,");
  EXPECT_EQ(ConfigNode::Parse("&l\tfals\t\tR\t\t*\n,\t", "p.yaml").As<std::string>(),
            "fals\t\tR\t\t* ,");
  // A vertical tab is a control character, which YAML text may not hold.
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("&\v\"&\",aa\t~\t", "v.yaml"); }),
            "v.yaml:1: YAML syntax error at column 2: control characters are not allowed "
            "(character 0x0B)");
  // A plain scalar root, a comment, a line that starts with ',' (found by
  // the fuzzer: "6l\t#\t\n,\t"); maps and flow collections with comments
  // and a scalar root without one read as before.
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("6l\t\t#\t\t\n,\t", "c.yaml"); }),
            "c.yaml:2: YAML syntax error at column 1: ',' outside a flow collection ([...] or "
            "{...})");
  EXPECT_THAT(ErrorOf([] { ConfigNode::Parse("x\n# c\n  , y", "e.yaml"); }),
              ::testing::HasSubstr("e.yaml:3: YAML syntax error at column 3: ','"));
  EXPECT_EQ(ConfigNode::Parse("a: [1 # one\n, 2]\n", "m.yaml")["a"].As<std::vector<int>>().size(),
            2u);
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("a: 1 # c\n,", "n.yaml"); }),
            "n.yaml:2: YAML syntax error at column 1: ',' outside a flow collection ([...] or "
            "{...})");
  EXPECT_EQ(ConfigNode::Parse("x\n, y", "s.yaml").As<std::string>(), "x , y");
  // Anchors where a document may hold them still read.
  const ConfigNode root = ConfigNode::Parse("&top\nx: &v 2\ny: *v\n", "ok.yaml");
  EXPECT_EQ(root.Get<int>("y"), 2);
  EXPECT_EQ(ConfigNode::Parse("&a [1, 2]", "l.yaml").As<std::vector<int>>().size(), 2u);
}

// Found by the configuration fuzzer: yaml-cpp 0.7 looped forever on a tag
// made of quotes and '&' before a flow map holding a quote and a ','
// (fuzz/corpus/config/tag_flow_quote_comma.yaml). The parser is libyaml
// now: the tag is refused where it stops being one (a tag is made of URI
// characters, YAML 1.2 section 6.9.1), and the same map after a proper tag
// reads as YAML says: keys 'b"' and 'c', both null.
TEST(ConfigRead, TagBeforeAFlowMapWithAQuoteIsASyntaxErrorNotAHang) {
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("!\"&&\"\"a {b\", c}", "g.yaml"); }),
            "g.yaml:1: YAML syntax error at column 2: did not find expected whitespace or line "
            "break (while scanning a tag from line 1, column 1)");
  const ConfigNode map = ConfigNode::Parse("!t {b\", c}", "m.yaml");
  EXPECT_EQ(map.Keys(), (std::vector<std::string>{"b\"", "c"}));
  EXPECT_TRUE(map["b\""].IsNull());
  EXPECT_TRUE(map["c"].IsNull());
  // A tag other than the non-specific '!' makes a quoted scalar plain (as
  // before); an untagged quoted one stays a string.
  EXPECT_EQ(ConfigNode::Parse("a: !t '3'\n", "t.yaml").Get<int>("a"), 3);
  EXPECT_EQ(ErrorOf([] { ConfigNode::Parse("a: ! '3'\n", "t.yaml").Get<int>("a"); }),
            "t.yaml:1: field 'a': expected an integer, got string \"3\"");
}

TEST(ConfigRead, LongUnknownKeysAreEchoedInPart) {
  // A damaged line folded into one 100-character key.
  const std::string key(100, 'k');
  EXPECT_EQ(ErrorOf([&] {
              ConfigNode::Parse(key + ": 1\n", "k.yaml").RequireOnlyKeys({"name"});
            }),
            "k.yaml:1: unknown key '" + std::string(60, 'k') +
                "... (100 characters)'; expected one of: name");
}
