// Writing configuration, parameter and summary files from nlohmann::json.
#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "ilc/io/atomic_file.h"
#include "ilc/io/config.h"

namespace ilc {
namespace {

// Shortest text that reads back as the same double, always with a '.' or an
// exponent so that it reads back as a number with a fraction.
std::string DoubleText(double value) {
  if (std::isnan(value)) return ".nan";
  if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  std::string text(buffer, result.ptr);
  if (text.find_first_of(".e") == std::string::npos) text += ".0";
  return text;
}

// Would a plain scalar with this text read back as something other than a
// string (number, bool, null) or be invalid? Then it must be quoted.
bool NeedsQuotes(const std::string& s) {
  if (s.empty() || s.size() > ConfigNode::kMaxScalarLength) return true;
  ConfigNode probe;
  try {
    probe = ConfigNode::Parse("v: " + s, "");
  } catch (const InputError&) {
    return true;  // not valid as a plain scalar
  }
  if (!probe.IsMap() || probe.size() != 1 || !probe.Has("v")) return true;
  const ConfigNode v = probe["v"];
  if (!v.IsScalar() || v.As<std::string>() != s) return true;
  return !v.ToJson().is_string();
}

bool AllScalars(const nlohmann::json& array) {
  for (const auto& e : array) {
    if (e.is_array() || e.is_object()) return false;
  }
  return true;
}

void Emit(YAML::Emitter& out, const nlohmann::json& value) {
  switch (value.type()) {
    case nlohmann::json::value_t::null:
      out << YAML::Null;
      break;
    case nlohmann::json::value_t::boolean:
      out << value.get<bool>();
      break;
    case nlohmann::json::value_t::number_integer:
      out << value.get<std::int64_t>();
      break;
    case nlohmann::json::value_t::number_unsigned:
      out << value.get<std::uint64_t>();
      break;
    case nlohmann::json::value_t::number_float:
      out << DoubleText(value.get<double>());
      break;
    case nlohmann::json::value_t::string: {
      const std::string& s = value.get_ref<const std::string&>();
      bool quote = false;
      try {
        quote = NeedsQuotes(s);
      } catch (const InputError&) {
        quote = true;
      }
      if (quote) out << YAML::DoubleQuoted;
      out << s;
      break;
    }
    case nlohmann::json::value_t::array:
      out << (AllScalars(value) ? YAML::Flow : YAML::Block) << YAML::BeginSeq;
      for (const auto& e : value) Emit(out, e);
      out << YAML::EndSeq;
      break;
    case nlohmann::json::value_t::object:
      out << YAML::BeginMap;
      for (auto it = value.begin(); it != value.end(); ++it) {
        out << YAML::Key << it.key() << YAML::Value;
        Emit(out, it.value());
      }
      out << YAML::EndMap;
      break;
    default:
      throw std::invalid_argument("WriteYaml: binary or discarded JSON values cannot be written");
  }
}

}  // namespace

std::string ToYamlString(const nlohmann::json& value) {
  YAML::Emitter out;
  out.SetNullFormat(YAML::LowerNull);
  Emit(out, value);
  if (!out.good()) throw std::runtime_error("YAML emitter error: " + out.GetLastError());
  return std::string(out.c_str()) + "\n";
}

void WriteYaml(const std::filesystem::path& path, const nlohmann::json& value) {
  WriteFileAtomically(path, ToYamlString(value));
}

void WriteJson(const std::filesystem::path& path, const nlohmann::json& value) {
  // dump() writes inf/nan as null; error_handler::replace keeps invalid
  // UTF-8 from aborting a summary.
  WriteFileAtomically(path,
                      value.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
}

void WriteConfigFile(const std::filesystem::path& path, const nlohmann::json& value) {
  const std::string ext = path.extension().string();
  if (ext == ".json") {
    WriteJson(path, value);
  } else if (ext == ".yaml" || ext == ".yml") {
    WriteYaml(path, value);
  } else {
    ILC_CHECK_ARGUMENT(false, "WriteConfigFile: ", path.string(), ": unknown extension '", ext,
                       "', expected .json, .yaml or .yml");
  }
}

nlohmann::json VectorToJson(const Eigen::Ref<const Eigen::VectorXd>& v) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v(i));
  return out;
}

nlohmann::json MatrixToJson(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    out.push_back(std::move(row));
  }
  return out;
}

}  // namespace ilc
