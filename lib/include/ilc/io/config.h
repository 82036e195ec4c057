#pragma once
// Configuration and parameter files (YAML 1.2 or JSON) with errors that
// point at the user's file.
//
// A ConfigNode is one node of a parsed document (a map, a list, a scalar or
// null) that remembers the file it came from, its line and column and its
// dotted path from the root ("law.Q", "joints[2].gear_ratio"). Every
// accessor that finds something it cannot use throws ilc::InputError whose
// what() reads
//
//   "<file>:<line>: field '<path>': expected a number, got 'abc'"
//
// JSON is read through the same parser (YAML 1.2 is a superset of JSON), so
// a .json file gives the same values and the same messages.
//
// Conventions (see docs/config-schema.md):
//  - keys are snake_case and carry their unit: cutoff_hz, sample_time_s,
//    torque_limit_nm; values are SI unless the key says otherwise;
//  - readers call RequireOnlyKeys() on every map, so a misspelt key is an
//    error rather than a silently ignored setting;
//  - a key given twice in one map is an error;
//  - numbers must be plain (unquoted) scalars: "1.5" in quotes is a string;
//  - booleans are true/false (YAML 1.2 core schema), not yes/no/on/off;
//  - an empty value ("key:" or "key: null") is null and is not a number,
//    string or list; write the default or leave the key out.
//
// Writing: WriteJson / WriteYaml / WriteConfigFile write an nlohmann::json
// value atomically (see atomic_file.h), so summaries and parameter files are
// whole or absent.

#include <Eigen/Core>
#include <cstddef>
#include <filesystem>
#include <initializer_list>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "ilc/core/enum_names.h"
#include "ilc/core/errors.h"

namespace ilc {

/// One node of a configuration document. Cheap to copy (shares the parsed
/// document). All accessors are const; the document is never modified.
class ConfigNode {
 public:
  /// What a node holds.
  enum class Kind { kNull, kScalar, kSequence, kMap };

  /// A null node with no file; Has() is false for every key.
  ConfigNode();

  /// Reads and parses a YAML or JSON file. Relative paths read by AsPath()
  /// are resolved against the directory of `path`.
  /// @throws InputError "<path>: cannot read file: <reason>" if it cannot
  ///         be read, "<path>:<line>: YAML syntax error at column <c>:
  ///         <reason>" on bad syntax (line and column 1-based), or the
  ///         structural errors of Parse().
  static ConfigNode LoadFile(const std::filesystem::path& path);

  /// Parses `text`; `file_name` is only used in messages (and relative
  /// paths from AsPath() are resolved against its directory).
  /// @throws InputError on syntax errors (as LoadFile), on more than one
  ///         document in the text, on a key given twice in one map ("duplicate
  ///         key 'gain' (first at line 3)"), on a non-scalar map key and on
  ///         documents nested deeper than 64 levels or with more than 10^6
  ///         nodes (which recursive or exponential YAML aliases produce),
  ///         on a key or value longer than kMaxScalarLength characters
  ///         (named with its line and key; a 10 MB value is refused before
  ///         the YAML parser reads it).
  static ConfigNode Parse(const std::string& text, const std::string& file_name);

  /// The longest key or value (a name, a path, a number) a document may
  /// hold, in characters: PATH_MAX on Linux.
  static constexpr std::size_t kMaxScalarLength = 4096;

  // --- What this node is -------------------------------------------------

  Kind kind() const { return kind_; }
  bool IsNull() const { return kind_ == Kind::kNull; }
  bool IsScalar() const { return kind_ == Kind::kScalar; }
  bool IsSequence() const { return kind_ == Kind::kSequence; }
  bool IsMap() const { return kind_ == Kind::kMap; }
  /// Number of entries of a map or list; 0 for null and scalars.
  std::size_t size() const;

  /// File name as given to LoadFile/Parse.
  const std::string& file() const;
  /// Dotted path from the root, "" for the root, e.g. "law.Q" or "q[1]".
  const std::string& path() const { return path_; }
  /// 1-based line and column of the node (of its key for null values).
  std::size_t line() const { return line_; }
  std::size_t column() const { return column_; }
  /// {file, line, path} for building an InputError about this node.
  InputLocation location() const;
  /// An InputError about this node, for checks the caller makes:
  /// `throw node["Q"].Error("must be symmetric");`
  InputError Error(const std::string& message) const;

  // --- Maps ----------------------------------------------------------------

  /// True if this is a map holding `key` (even with a null value).
  bool Has(const std::string& key) const;
  /// The value of a required key.
  /// @throws InputError "<file>:<line>: missing required key 'law.Q'" (line
  ///         of the map) if absent, or "expected a map ..., got ..." if this
  ///         node is not a map.
  ConfigNode operator[](const std::string& key) const;
  /// Keys of a map in file order. @throws InputError if not a map.
  std::vector<std::string> Keys() const;
  /// @throws InputError "<file>:<line>: unknown key 'law.gian' (did you
  ///         mean 'gain'?); expected one of: gain, cutoff_hz, order" at the
  ///         first key not in `allowed` (the hint only for a near miss), or
  ///         if this node is not a map.
  void RequireOnlyKeys(std::initializer_list<std::string_view> allowed) const;
  void RequireOnlyKeys(const std::vector<std::string>& allowed) const;

  // --- Lists ---------------------------------------------------------------

  /// Element `i` of a list, path "<path>[i]".
  /// @throws InputError if not a list or `i` is out of range.
  ConfigNode Element(std::size_t i) const;
  /// All elements of a list. @throws InputError if not a list.
  std::vector<ConfigNode> Elements() const;

  // --- Values --------------------------------------------------------------

  /// Converts the node to T. Supported T:
  ///  - double: a plain number (1, -2.5, 1e-3, .inf, -.inf); .nan, quoted
  ///    strings and anything else are refused;
  ///  - int: a plain integer in int range (no fraction, no exponent);
  ///  - bool: true/false (also True/TRUE, False/FALSE);
  ///  - std::string: any scalar, quoted or not, as written;
  ///  - std::vector<double>, std::vector<int>, std::vector<std::string>,
  ///    Eigen::VectorXd: a flat list ([1, 2, 3] or one "- x" per line);
  ///  - Eigen::MatrixXd: a list of rows, [[1, 0], [0, 1]], all rows of the
  ///    same length; [] is the 0x0 matrix. A flat list is refused (a row or a
  ///    column would be a guess).
  /// @throws InputError naming the field, its line and the expected type,
  ///         e.g. "expected a number, got 'abc'" or, for an element,
  ///         field 'law.Q[1][0]'.
  template <class T>
  T As() const {
    static_assert(sizeof(T) == 0, "ConfigNode::As<T>: unsupported type, see config.h");
  }

  /// A file path, resolved against the directory of the configuration file
  /// when relative (so a config can name logs beside it).
  /// @throws InputError if not a non-empty string.
  std::filesystem::path AsPath() const;

  /// A string that must be one of `allowed`.
  /// @throws InputError "expected one of: causal, zero_phase; got 'zerophase'".
  std::string AsChoice(std::initializer_list<std::string_view> allowed) const;
  std::string AsChoice(const std::vector<std::string_view>& allowed) const;

  /// The value of `table` (ilc/core/enum_names.h) this string names.
  /// @throws InputError as AsChoice, listing the table's names.
  template <class Enum, std::size_t N>
  Enum AsEnum(const EnumNames<Enum, N>& table) const {
    std::vector<std::string_view> names;
    for (const auto& entry : table) names.push_back(entry.second);
    return *FromName(table, AsChoice(names));
  }

  /// A number (int or double) in the closed interval [lo, hi].
  /// @throws InputError "must be in [lo, hi], got <value as written>".
  template <class T>
  T AsInRange(T lo, T hi) const {
    static_assert(std::is_same_v<T, double> || std::is_same_v<T, int>,
                  "AsInRange: T must be double or int");
    const T value = As<T>();
    if (!(value >= lo && value <= hi)) ThrowOutOfRange(RangeText(lo, hi));
    return value;
  }

  /// A number (int or double) > 0. @throws InputError "must be > 0, got -2".
  template <class T>
  T AsPositive() const {
    static_assert(std::is_same_v<T, double> || std::is_same_v<T, int>,
                  "AsPositive: T must be double or int");
    const T value = As<T>();
    if (!(value > T(0))) ThrowOutOfRange("must be > 0");
    return value;
  }

  // --- Shorthands for map entries -----------------------------------------

  /// Required key: (*this)[key].As<T>().
  template <class T>
  T Get(const std::string& key) const {
    return (*this)[key].template As<T>();
  }
  /// Optional key: its value if present, `fallback` if absent. A present
  /// key with an unusable value (including null) is an error, never
  /// silently replaced by the fallback.
  template <class T>
  T Get(const std::string& key, const T& fallback) const {
    return Has(key) ? (*this)[key].template As<T>() : fallback;
  }
  /// Optional string key with a literal fallback: Get("mode", "causal").
  std::string Get(const std::string& key, const char* fallback) const {
    return Get<std::string>(key, std::string(fallback));
  }

  template <class T>
  T GetInRange(const std::string& key, T lo, T hi) const {
    return (*this)[key].AsInRange(lo, hi);
  }
  /// Optional key in [lo, hi]; the fallback is not checked.
  template <class T>
  T GetInRange(const std::string& key, T lo, T hi, T fallback) const {
    return Has(key) ? (*this)[key].AsInRange(lo, hi) : fallback;
  }
  template <class T>
  T GetPositive(const std::string& key) const {
    return (*this)[key].template AsPositive<T>();
  }
  /// Optional key > 0; the fallback is not checked.
  template <class T>
  T GetPositive(const std::string& key, T fallback) const {
    return Has(key) ? (*this)[key].template AsPositive<T>() : fallback;
  }
  std::string GetChoice(const std::string& key,
                        std::initializer_list<std::string_view> allowed) const {
    return (*this)[key].AsChoice(allowed);
  }
  std::string GetChoice(const std::string& key, std::initializer_list<std::string_view> allowed,
                        const std::string& fallback) const {
    return Has(key) ? (*this)[key].AsChoice(allowed) : fallback;
  }
  /// The enum named by `key` (required, or `fallback` if absent).
  template <class Enum, std::size_t N>
  Enum GetEnum(const std::string& key, const EnumNames<Enum, N>& table) const {
    return (*this)[key].AsEnum(table);
  }
  template <class Enum, std::size_t N>
  Enum GetEnum(const std::string& key, const EnumNames<Enum, N>& table, Enum fallback) const {
    return Has(key) ? (*this)[key].AsEnum(table) : fallback;
  }

  /// The node as JSON (numbers stay strings unless they parse as int or
  /// double; null -> null; true/false -> bool). For echoing a configuration
  /// into a summary.
  nlohmann::json ToJson() const;

 private:
  struct Document;
  struct Handle;
  ConfigNode(std::shared_ptr<const Document> document, std::shared_ptr<const Handle> node,
             std::string path, std::size_t line, std::size_t column);
  ConfigNode Child(const Handle& child, std::string path, std::size_t fallback_line,
                   std::size_t fallback_column) const;
  [[noreturn]] void ThrowExpected(const std::string& what) const;
  [[noreturn]] void ThrowOutOfRange(const std::string& condition) const;
  static std::string RangeText(double lo, double hi);
  static std::string RangeText(int lo, int hi);
  const std::string& Scalar() const;

  std::shared_ptr<const Document> document_;
  std::shared_ptr<const Handle> node_;
  Kind kind_ = Kind::kNull;
  std::string path_;
  std::size_t line_ = 0;
  std::size_t column_ = 0;
};

template <>
double ConfigNode::As<double>() const;
template <>
int ConfigNode::As<int>() const;
template <>
bool ConfigNode::As<bool>() const;
template <>
std::string ConfigNode::As<std::string>() const;
template <>
std::vector<double> ConfigNode::As<std::vector<double>>() const;
template <>
std::vector<int> ConfigNode::As<std::vector<int>>() const;
template <>
std::vector<std::string> ConfigNode::As<std::vector<std::string>>() const;
template <>
Eigen::VectorXd ConfigNode::As<Eigen::VectorXd>() const;
template <>
Eigen::MatrixXd ConfigNode::As<Eigen::MatrixXd>() const;

// --- Writing -------------------------------------------------------------

/// Writes `value` as JSON (indent 2, trailing newline) atomically. Non-finite
/// doubles become null (JSON has no inf/nan).
/// @throws std::runtime_error naming the path if it cannot be written.
void WriteJson(const std::filesystem::path& path, const nlohmann::json& value);

/// Writes `value` as block-style YAML atomically. Doubles are written in
/// the shortest form that reads back bit-identical; inf/nan as .inf/.nan;
/// strings that would read back as another type are quoted.
/// @throws std::runtime_error naming the path if it cannot be written.
void WriteYaml(const std::filesystem::path& path, const nlohmann::json& value);

/// The YAML text WriteYaml writes.
std::string ToYamlString(const nlohmann::json& value);

/// WriteJson for a ".json" extension, WriteYaml for ".yaml"/".yml".
/// @throws std::invalid_argument for any other extension.
void WriteConfigFile(const std::filesystem::path& path, const nlohmann::json& value);

/// A vector as a JSON list, a matrix as a list of rows (the layout
/// ConfigNode::As<Eigen::MatrixXd>() reads).
nlohmann::json VectorToJson(const Eigen::Ref<const Eigen::VectorXd>& v);
nlohmann::json MatrixToJson(const Eigen::Ref<const Eigen::MatrixXd>& m);

}  // namespace ilc
