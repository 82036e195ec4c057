#pragma once
// One table of names per enum: the text that configuration files,
// summaries and the command line use for each value, so that reading and
// writing an enum go through the same table and cannot drift apart.
//
//   inline constexpr EnumNames<PadType, 4> kPadTypeNames{{
//       {PadType::kConstant, "constant"}, {PadType::kOdd, "odd"}, ...}};
//   NameOf(kPadTypeNames, PadType::kOdd)        -> "odd"
//   FromName(kPadTypeNames, "odd")              -> PadType::kOdd
//   ConfigNode::GetEnum("pad", kPadTypeNames, PadType::kConstant)   (ilc/io/config.h)

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ilc {

template <class Enum, std::size_t N>
using EnumNames = std::array<std::pair<Enum, std::string_view>, N>;

/// The name of `value`, or "" if the table does not list it.
template <class Enum, std::size_t N>
constexpr std::string_view NameOf(const EnumNames<Enum, N>& table, Enum value) {
  for (const auto& [v, name] : table) {
    if (v == value) return name;
  }
  return {};
}

/// The value named `name` (exact, case-sensitive), or nullopt.
template <class Enum, std::size_t N>
constexpr std::optional<Enum> FromName(const EnumNames<Enum, N>& table, std::string_view name) {
  for (const auto& [v, n] : table) {
    if (n == name) return v;
  }
  return std::nullopt;
}

/// The names in table order (for messages: "expected one of ...").
template <class Enum, std::size_t N>
std::vector<std::string> AllNames(const EnumNames<Enum, N>& table) {
  std::vector<std::string> names;
  names.reserve(N);
  for (const auto& entry : table) names.emplace_back(entry.second);
  return names;
}

}  // namespace ilc
