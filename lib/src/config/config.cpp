#include "ilc/io/config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string_view>
#include <system_error>
#include <unordered_map>

#include "ilc/io/atomic_file.h"

namespace ilc {
namespace fs = std::filesystem;

struct ConfigNode::Document {
  std::string file;
  fs::path directory;  // for AsPath()
};

struct ConfigNode::Handle {
  YAML::Node node;
};

namespace {

constexpr int kMaxDepth = 64;
constexpr std::size_t kMaxNodes = 1000000;

ConfigNode::Kind KindOf(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      return ConfigNode::Kind::kScalar;
    case YAML::NodeType::Sequence:
      return ConfigNode::Kind::kSequence;
    case YAML::NodeType::Map:
      return ConfigNode::Kind::kMap;
    default:
      return ConfigNode::Kind::kNull;
  }
}

std::size_t Line1(const YAML::Mark& mark) { return static_cast<std::size_t>(mark.line) + 1; }
std::size_t Column1(const YAML::Mark& mark) { return static_cast<std::size_t>(mark.column) + 1; }

// yaml-cpp marks are 0-based; null values carry the position of the next
// token, so callers pass the key's position for those.
bool HasUsableMark(const YAML::Node& node) {
  return !node.Mark().is_null() && node.Type() != YAML::NodeType::Null;
}

// A quoted scalar ("1.5", '2') is a string even if it looks like a number.
bool IsPlain(const YAML::Node& node) { return node.Tag() != "!"; }

std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      return IsPlain(node) ? "'" + node.Scalar() + "'" : "string \"" + node.Scalar() + "\"";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a map";
    default:
      return "an empty value (null)";
  }
}

bool ParseDouble(const std::string& s, double* out) {
  if (s == ".inf" || s == ".Inf" || s == ".INF" || s == "+.inf" || s == "+.Inf" || s == "+.INF") {
    *out = std::numeric_limits<double>::infinity();
    return true;
  }
  if (s == "-.inf" || s == "-.Inf" || s == "-.INF") {
    *out = -std::numeric_limits<double>::infinity();
    return true;
  }
  const char* begin = s.data();
  const char* end = s.data() + s.size();
  if (begin != end && *begin == '+') {
    ++begin;
    if (begin != end && *begin == '-') return false;
  }
  if (begin == end) return false;
  // from_chars would accept "inf"/"nan"; YAML spells them .inf/.nan.
  const char* first = (*begin == '-' && begin + 1 != end) ? begin + 1 : begin;
  if (!(std::isdigit(static_cast<unsigned char>(*first)) || *first == '.')) return false;
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr != end || std::isnan(value)) return false;
  *out = value;
  return true;
}

bool ParseInt(const std::string& s, int* out) {
  const char* begin = s.data();
  const char* end = s.data() + s.size();
  if (begin != end && *begin == '+') {
    ++begin;
    if (begin != end && *begin == '-') return false;
  }
  if (begin == end) return false;
  int value = 0;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr != end) return false;
  *out = value;
  return true;
}

bool ParseBool(const std::string& s, bool* out) {
  if (s == "true" || s == "True" || s == "TRUE") {
    *out = true;
    return true;
  }
  if (s == "false" || s == "False" || s == "FALSE") {
    *out = false;
    return true;
  }
  return false;
}

// Optimal string alignment distance: edits plus adjacent transpositions, so
// "gian" is one step from "gain".
std::size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[a.size()][b.size()];
}

std::string JoinPath(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string JoinList(const std::vector<std::string_view>& items) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += ", ";
    out += items[i];
  }
  return out;
}

std::string TooLong(std::size_t length) {
  return "a value of " + std::to_string(length) + " characters, more than the " +
         std::to_string(ConfigNode::kMaxScalarLength) + " a configuration key or value may hold";
}

// Structural checks the parser does not make: duplicate keys, non-scalar
// keys, over-long keys and values, depth and size (yaml-cpp builds cyclic
// graphs for "&a [*a]"). `path` is the node's key path, for messages.
void Validate(const YAML::Node& node, const std::string& file, const std::string& path, int depth,
              std::size_t* count) {
  if (node.IsScalar() && node.Scalar().size() > ConfigNode::kMaxScalarLength) {
    const std::size_t line = node.Mark().is_null() ? 0 : Line1(node.Mark());
    throw InputError({file, line, path}, TooLong(node.Scalar().size()));
  }
  if (++*count > kMaxNodes) {
    throw InputError({file, 0, ""}, "document has more than 1000000 nodes (recursive aliases?)");
  }
  if (depth > kMaxDepth) {
    const std::size_t line = node.Mark().is_null() ? 0 : Line1(node.Mark());
    throw InputError({file, line, ""}, "document nested deeper than 64 levels (recursive alias?)");
  }
  if (node.IsMap()) {
    std::unordered_map<std::string, std::size_t> seen;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::size_t line = Line1(it->first.Mark());
      if (!it->first.IsScalar()) {
        throw InputError({file, line, ""},
                         "map keys must be plain names, got " + Describe(it->first));
      }
      if (it->first.Scalar().size() > ConfigNode::kMaxScalarLength) {
        throw InputError({file, line, ""}, "a key of " + std::to_string(it->first.Scalar().size()) +
                                               " characters, more than the " +
                                               std::to_string(ConfigNode::kMaxScalarLength) +
                                               " a configuration key or value may hold");
      }
      const auto [where, inserted] = seen.emplace(it->first.Scalar(), line);
      if (!inserted) {
        throw InputError({file, line, ""}, "duplicate key '" + it->first.Scalar() +
                                               "' (first at line " + std::to_string(where->second) +
                                               ")");
      }
      Validate(it->second, file, JoinPath(path, it->first.Scalar()), depth + 1, count);
    }
  } else if (node.IsSequence()) {
    std::size_t i = 0;
    for (const YAML::Node& element : node) {
      Validate(element, file, path + "[" + std::to_string(i++) + "]", depth + 1, count);
    }
  }
}

}  // namespace

ConfigNode::ConfigNode()
    : document_(std::make_shared<Document>()), node_(std::make_shared<Handle>()) {}

ConfigNode::ConfigNode(std::shared_ptr<const Document> document, std::shared_ptr<const Handle> node,
                       std::string path, std::size_t line, std::size_t column)
    : document_(std::move(document)),
      node_(std::move(node)),
      kind_(KindOf(node_->node)),
      path_(std::move(path)),
      line_(line),
      column_(column) {}

ConfigNode ConfigNode::LoadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::error_code ec;
  if (!in || fs::is_directory(path, ec)) {
    const std::string reason = !fs::exists(path, ec)        ? "no such file"
                               : fs::is_directory(path, ec) ? "is a directory"
                                                            : "permission denied or unreadable";
    throw InputError({path.string(), 0, ""}, "cannot read file: " + reason);
  }
  std::ostringstream text;
  text << in.rdbuf();
  return Parse(text.str(), path.string());
}

namespace {

// yaml-cpp (0.7) loops forever on a ',' where a document's root starts or
// after a root that is a flow collection or a quoted scalar ("[1], 2",
// "'q', 1", ", x", "\"\"t\n,"): such text is a syntax error, refused here
// with its line and column before yaml-cpp sees it.
void RefuseCommaAfterRoot(const std::string& text, const std::string& file_name) {
  std::size_t i = 0, line = 1, line_start = 0;
  const std::size_t n = text.size();
  const auto fail = [&] {
    throw InputError({file_name, line, ""},
                     "YAML syntax error at column " + std::to_string(i - line_start + 1) +
                         ": ',' outside a flow collection ([...] or {...})");
  };
  const auto newline = [&] {
    ++line;
    line_start = i + 1;
  };
  // Skips blanks, line breaks, comments, directives and document markers;
  // true if it passed a marker (another document begins).
  const auto skip = [&] {
    bool marker = false;
    while (i < n) {
      const char c = text[i];
      const bool at_line_start = i == line_start;
      if (c == '\n') {
        newline();
        ++i;
      } else if (c == ' ' || c == '\t' || c == '\r') {
        ++i;
      } else if (c == '#' || (at_line_start && c == '%')) {
        while (i < n && text[i] != '\n') ++i;
      } else if (at_line_start && text.compare(i, 3, "---") == 0 &&
                 (i + 3 == n || std::isspace(static_cast<unsigned char>(text[i + 3])))) {
        i += 3;
        marker = true;
      } else {
        return marker;
      }
    }
    return marker;
  };
  // Moves past the quoted scalar starting at i (its quote).
  const auto skip_quoted = [&] {
    const char q = text[i++];
    while (i < n) {
      const char c = text[i];
      if (c == '\n') newline();
      if (q == '"' && c == '\\') {
        i += 2;
        continue;
      }
      ++i;
      if (c == q) {
        if (q == '\'' && i < n && text[i] == '\'') {
          ++i;  // '' inside single quotes
          continue;
        }
        return;
      }
    }
  };
  // An anchor, tag or alias token: up to a YAML blank or line break (not
  // any isspace: "\v" is part of an anchor's name) or a flow indicator.
  const auto skip_token = [&] {
    ++i;
    while (i < n && std::string_view(" \t\r\n,[]{}").find(text[i]) == std::string_view::npos) {
      ++i;
    }
  };
  while (true) {
    skip();
    if (i >= n) return;
    // Node properties before the root's value ("&a", "!tag"): yaml-cpp
    // loops on a ',' after them as well ("&\",a").
    bool properties = false;
    while (i < n && (text[i] == '&' || text[i] == '!')) {
      skip_token();
      skip();
      properties = true;
    }
    if (i >= n) return;
    const char c = text[i];
    if (c == ',') fail();
    if (c == '*') {
      skip_token();  // an alias as the root: checked as a quoted root is
    } else if (c == '[' || c == '{') {
      int depth = 0;
      while (i < n) {
        const char d = text[i];
        if (d == '"' || d == '\'') {
          const char before = i == 0 ? ' ' : text[i - 1];
          if (std::isspace(static_cast<unsigned char>(before)) || before == '[' ||
              before == '{' || before == ',' || before == ':') {
            skip_quoted();
            continue;
          }
        }
        if (d == '\n') newline();
        ++i;
        if (d == '[' || d == '{') ++depth;
        if ((d == ']' || d == '}') && --depth == 0) break;
      }
    } else if (c == '"' || c == '\'') {
      skip_quoted();
    } else {
      // A plain value after an anchor or tag, then a line that starts
      // with ',': yaml-cpp loops as well ("&a x\n,").
      if (properties) {
        std::size_t at = i, at_line = line, at_line_start = line_start;
        while ((at = text.find('\n', at)) != std::string::npos) {
          ++at_line;
          at_line_start = ++at;
          while (at < n && (text[at] == ' ' || text[at] == '\t')) ++at;
          if (at < n && text[at] == ',') {
            throw InputError({file_name, at_line, ""},
                             "YAML syntax error at column " + std::to_string(at - at_line_start + 1) +
                                 ": ',' outside a flow collection ([...] or {...})");
          }
          if (text.compare(at_line_start, 3, "---") == 0 &&
              (at_line_start + 3 == n ||
               std::isspace(static_cast<unsigned char>(text[at_line_start + 3])))) {
            break;  // the next document
          }
        }
      }
      // A plain scalar as the root (no mapping or sequence on its first
      // line), a comment, then a line that starts with ',': yaml-cpp loops
      // too ("x #c\n,", "x\n#c\n,"). A comment ends a plain scalar, so
      // the ',' would start a node in block context: a syntax error.
      if (!properties && c != '-' && c != '?') {
        const std::size_t eol = std::min(text.find('\n', i), n);
        const std::string_view first(text.data() + i, eol - i);
        bool mapping = false;
        for (std::size_t k = 0; k < first.size() && first[k] != '#'; ++k) {
          if (first[k] == ':' && (k + 1 == first.size() || first[k + 1] == ' ' ||
                                  first[k + 1] == '\t' || first[k + 1] == '\r')) {
            mapping = true;
          }
        }
        bool comment = false;
        std::size_t at = i, at_line = line, at_line_start = line_start;
        while (!mapping && at < n) {
          const std::size_t line_end = std::min(text.find('\n', at), n);
          for (std::size_t k = at; k < line_end; ++k) {
            if (text[k] == '#' && (k == at_line_start || text[k - 1] == ' ' || text[k - 1] == '\t')) {
              comment = true;
              break;
            }
          }
          if (line_end >= n) break;
          at = line_end + 1;
          ++at_line;
          at_line_start = at;
          std::size_t first_char = at;
          while (first_char < n && (text[first_char] == ' ' || text[first_char] == '\t')) ++first_char;
          if (text.compare(at_line_start, 3, "---") == 0) break;  // the next document
          if (comment && first_char < n && text[first_char] == ',') {
            throw InputError({file_name, at_line, ""},
                             "YAML syntax error at column " +
                                 std::to_string(first_char - at_line_start + 1) +
                                 ": ',' outside a flow collection ([...] or {...})");
          }
        }
      }
      // A block or plain root: yaml-cpp handles it; the next document, if
      // any, starts after a line "---".
      std::size_t next = text.find("\n---", i);
      while (next != std::string::npos && next + 4 < n &&
             !std::isspace(static_cast<unsigned char>(text[next + 4]))) {
        next = text.find("\n---", next + 1);
      }
      if (next == std::string::npos) return;
      line += static_cast<std::size_t>(std::count(text.begin() + static_cast<std::ptrdiff_t>(i),
                                                  text.begin() + static_cast<std::ptrdiff_t>(next),
                                                  '\n'));
      i = next;  // at the line break before the marker
      continue;
    }
    const std::size_t root_line = line;
    const bool another = skip();
    if (i >= n) return;
    if (text[i] == ',') fail();
    if (another) continue;
    // Only a ':' on the same line (the root is a mapping's first key) may
    // follow a flow or quoted root; yaml-cpp loops on some other text.
    if (text[i] == ':' && line == root_line) return;
    throw InputError({file_name, line, ""},
                     "YAML syntax error at column " + std::to_string(i - line_start + 1) +
                         ": text after the document's value");
  }
}

// YAML text is Unicode (YAML 1.2, section 5.2; UTF-8 here): a byte that is
// not part of a valid UTF-8 sequence (a Latin-1 file, a binary file) is
// refused with its line and column, before it reaches a JSON output.
void RefuseInvalidUtf8(const std::string& text, const std::string& file_name) {
  std::size_t line = 1, line_start = 0;
  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n;) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      if (c == '\n') {
        ++line;
        line_start = i + 1;
      }
      ++i;
      continue;
    }
    std::size_t length = 0;
    std::uint32_t code = 0;
    if ((c & 0xE0) == 0xC0) {
      length = 2;
      code = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      length = 3;
      code = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      length = 4;
      code = c & 0x07;
    }
    bool valid = length > 0 && i + length <= n;
    for (std::size_t k = 1; valid && k < length; ++k) {
      const auto next = static_cast<unsigned char>(text[i + k]);
      valid = (next & 0xC0) == 0x80;
      code = (code << 6) | (next & 0x3F);
    }
    // Overlong forms, surrogates and code points above U+10FFFF.
    static constexpr std::uint32_t kMin[] = {0, 0, 0x80, 0x800, 0x10000};
    valid = valid && code >= kMin[length] && code <= 0x10FFFF && !(code >= 0xD800 && code <= 0xDFFF);
    if (!valid) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02X", c);
      throw InputError({file_name, line, ""},
                       "byte " + std::string(hex) + " at column " +
                           std::to_string(i - line_start + 1) +
                           " is not UTF-8 text (save the file as UTF-8)");
    }
    i += length;
  }
}

// A run of more than kMaxScalarLength characters without a line break or
// a ',' can only be one key or value (a name, a quoted string) that Validate
// would refuse after yaml-cpp spent about 80 ms per MB on it: refused here,
// with its line and the key in front of it on that line.
void RefuseOverlongRuns(const std::string& text, const std::string& file_name) {
  const std::size_t limit = ConfigNode::kMaxScalarLength;
  std::size_t line = 1, line_start = 0, run_start = 0;
  for (std::size_t i = 0; i <= text.size(); ++i) {
    const bool end = i == text.size();
    const char c = end ? '\n' : text[i];
    if (c != '\n' && c != ',') continue;
    if (i - run_start > limit) {
      // The key: the plain name before the first ':' of the line, if any.
      const std::string head = text.substr(line_start, std::min<std::size_t>(i - line_start, 80));
      std::string key;
      const std::size_t colon = head.find(':');
      if (colon != std::string::npos) {
        std::size_t a = 0, b = colon;
        while (a < b && (head[a] == ' ' || head[a] == '-' || head[a] == '{' || head[a] == '"')) ++a;
        while (b > a && (head[b - 1] == ' ' || head[b - 1] == '"')) --b;
        key = head.substr(a, b - a);
        const bool plain = !key.empty() && std::all_of(key.begin(), key.end(), [](char k) {
          return std::isalnum(static_cast<unsigned char>(k)) || k == '_' || k == '-' || k == '.';
        });
        if (!plain) key.clear();
      }
      // The value's length: after the key's ':' and blanks (and a quote).
      std::size_t from = run_start;
      if (!key.empty()) {
        from = std::max(from, line_start + colon + 1);
        while (from < i && (text[from] == ' ' || text[from] == '"' || text[from] == '\'')) ++from;
      }
      std::size_t to = i;
      while (to > from && (text[to - 1] == '"' || text[to - 1] == '\'' || text[to - 1] == ' ' ||
                           text[to - 1] == '\r')) {
        --to;
      }
      if (to - from > limit) throw InputError({file_name, line, key}, TooLong(to - from));
    }
    run_start = i + 1;
    if (c == '\n') {
      ++line;
      line_start = i + 1;
    }
  }
}

}  // namespace

ConfigNode ConfigNode::Parse(const std::string& text, const std::string& file_name) {
  // YAML text holds no NUL byte (YAML 1.2, section 5.1).
  if (const std::size_t nul = text.find('\0'); nul != std::string::npos) {
    const std::size_t line_start = text.rfind('\n', nul);
    const std::size_t column = line_start == std::string::npos ? nul + 1 : nul - line_start;
    throw InputError({file_name, static_cast<std::size_t>(std::count(text.begin(),
                                                                     text.begin() +
                                                                         static_cast<std::ptrdiff_t>(nul),
                                                                     '\n')) +
                                     1,
                      ""},
                     "NUL byte at column " + std::to_string(column) +
                         ": not a text file (YAML or JSON expected)");
  }
  RefuseInvalidUtf8(text, file_name);
  RefuseOverlongRuns(text, file_name);
  RefuseCommaAfterRoot(text, file_name);
  std::vector<YAML::Node> documents;
  try {
    documents = YAML::LoadAll(text);
  } catch (const YAML::Exception& e) {
    const std::size_t line = e.mark.is_null() ? 0 : Line1(e.mark);
    const std::string column =
        e.mark.is_null() ? "" : " at column " + std::to_string(Column1(e.mark));
    throw InputError({file_name, line, ""}, "YAML syntax error" + column + ": " + e.msg);
  }
  if (documents.size() > 1) {
    throw InputError({file_name, 0, ""}, "expected one YAML document, found " +
                                             std::to_string(documents.size()) +
                                             " (separated by '---')");
  }
  auto handle = std::make_shared<Handle>();
  if (!documents.empty()) handle->node = documents.front();
  std::size_t count = 0;
  Validate(handle->node, file_name, "", 0, &count);
  auto document = std::make_shared<Document>();
  document->file = file_name;
  document->directory = fs::path(file_name).parent_path();
  const YAML::Node& root = handle->node;
  const std::size_t line = HasUsableMark(root) ? Line1(root.Mark()) : 1;
  const std::size_t column = HasUsableMark(root) ? Column1(root.Mark()) : 1;
  return ConfigNode(std::move(document), std::move(handle), "", line, column);
}

ConfigNode ConfigNode::Child(const Handle& child, std::string path, std::size_t fallback_line,
                             std::size_t fallback_column) const {
  const YAML::Node& n = child.node;
  const bool usable = HasUsableMark(n);
  return ConfigNode(document_, std::make_shared<Handle>(child), std::move(path),
                    usable ? Line1(n.Mark()) : fallback_line,
                    usable ? Column1(n.Mark()) : fallback_column);
}

std::size_t ConfigNode::size() const { return (IsMap() || IsSequence()) ? node_->node.size() : 0; }

const std::string& ConfigNode::file() const { return document_->file; }

InputLocation ConfigNode::location() const { return {document_->file, line_, path_}; }

InputError ConfigNode::Error(const std::string& message) const {
  return InputError(location(), message);
}

void ConfigNode::ThrowExpected(const std::string& what) const {
  throw Error("expected " + what + ", got " + Describe(node_->node));
}

void ConfigNode::ThrowOutOfRange(const std::string& condition) const {
  throw Error(condition + ", got " + node_->node.Scalar());
}

std::string ConfigNode::RangeText(double lo, double hi) {
  std::ostringstream os;
  os.precision(std::numeric_limits<double>::max_digits10 - 2);
  os << "must be in [" << lo << ", " << hi << "]";
  return os.str();
}

std::string ConfigNode::RangeText(int lo, int hi) {
  return "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
}

const std::string& ConfigNode::Scalar() const { return node_->node.Scalar(); }

bool ConfigNode::Has(const std::string& key) const {
  if (!IsMap()) return false;
  for (auto it = node_->node.begin(); it != node_->node.end(); ++it) {
    if (it->first.Scalar() == key) return true;
  }
  return false;
}

ConfigNode ConfigNode::operator[](const std::string& key) const {
  if (!IsMap()) {
    if (path_.empty()) ThrowExpected("a map of key: value pairs");
    ThrowExpected("a map of key: value pairs (looking for key '" + key + "')");
  }
  for (auto it = node_->node.begin(); it != node_->node.end(); ++it) {
    if (it->first.Scalar() == key) {
      return Child(Handle{it->second}, JoinPath(path_, key), Line1(it->first.Mark()),
                   Column1(it->first.Mark()));
    }
  }
  throw InputError({document_->file, line_, ""},
                   "missing required key '" + JoinPath(path_, key) + "'");
}

std::vector<std::string> ConfigNode::Keys() const {
  if (!IsMap()) ThrowExpected("a map of key: value pairs");
  std::vector<std::string> keys;
  keys.reserve(node_->node.size());
  for (auto it = node_->node.begin(); it != node_->node.end(); ++it) {
    keys.push_back(it->first.Scalar());
  }
  return keys;
}

void ConfigNode::RequireOnlyKeys(std::initializer_list<std::string_view> allowed) const {
  RequireOnlyKeys(std::vector<std::string>(allowed.begin(), allowed.end()));
}

void ConfigNode::RequireOnlyKeys(const std::vector<std::string>& allowed) const {
  if (!IsMap()) ThrowExpected("a map of key: value pairs");
  for (auto it = node_->node.begin(); it != node_->node.end(); ++it) {
    const std::string& key = it->first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string hint;
    std::size_t best = std::numeric_limits<std::size_t>::max();
    for (const std::string& candidate : allowed) {
      const std::size_t d = EditDistance(key, candidate);
      if (d < best && d <= std::max<std::size_t>(1, candidate.size() / 3)) {
        best = d;
        hint = " (did you mean '" + candidate + "'?)";
      }
    }
    std::vector<std::string_view> names(allowed.begin(), allowed.end());
    // A key made of a whole folded line is echoed in part.
    std::string shown = JoinPath(path_, key);
    if (shown.size() > 80) {
      shown = shown.substr(0, 60) + "... (" + std::to_string(shown.size()) + " characters)";
    }
    throw InputError(
        {document_->file, Line1(it->first.Mark()), ""},
        "unknown key '" + shown + "'" + hint +
            (names.empty() ? "; this map takes no keys" : "; expected one of: " + JoinList(names)));
  }
}

ConfigNode ConfigNode::Element(std::size_t i) const {
  if (!IsSequence()) ThrowExpected("a list");
  if (i >= node_->node.size()) {
    throw Error("expected at least " + std::to_string(i + 1) + " elements, got " +
                std::to_string(node_->node.size()));
  }
  return Child(Handle{node_->node[i]}, path_ + "[" + std::to_string(i) + "]", line_, column_);
}

std::vector<ConfigNode> ConfigNode::Elements() const {
  if (!IsSequence()) ThrowExpected("a list");
  std::vector<ConfigNode> out;
  out.reserve(node_->node.size());
  std::size_t i = 0;
  for (const YAML::Node& element : node_->node) {
    out.push_back(Child(Handle{element}, path_ + "[" + std::to_string(i) + "]", line_, column_));
    ++i;
  }
  return out;
}

template <>
double ConfigNode::As<double>() const {
  double value = 0.0;
  if (!IsScalar() || !IsPlain(node_->node) || !ParseDouble(Scalar(), &value)) {
    ThrowExpected("a number");
  }
  return value;
}

template <>
int ConfigNode::As<int>() const {
  int value = 0;
  if (!IsScalar() || !IsPlain(node_->node) || !ParseInt(Scalar(), &value)) {
    ThrowExpected("an integer");
  }
  return value;
}

template <>
bool ConfigNode::As<bool>() const {
  bool value = false;
  if (!IsScalar() || !IsPlain(node_->node) || !ParseBool(Scalar(), &value)) {
    ThrowExpected("true or false");
  }
  return value;
}

template <>
std::string ConfigNode::As<std::string>() const {
  if (!IsScalar()) ThrowExpected("a string");
  return Scalar();
}

namespace {
template <class T>
std::vector<T> ListOf(const ConfigNode& node, const char* what) {
  if (!node.IsSequence())
    throw node.Error(std::string("expected a list of ") + what + ", got " +
                     (node.IsMap()      ? "a map"
                      : node.IsScalar() ? "'" + node.As<std::string>() + "'"
                                        : "an empty value (null)"));
  std::vector<T> out;
  out.reserve(node.size());
  for (const ConfigNode& element : node.Elements()) out.push_back(element.As<T>());
  return out;
}
}  // namespace

template <>
std::vector<double> ConfigNode::As<std::vector<double>>() const {
  return ListOf<double>(*this, "numbers");
}

template <>
std::vector<int> ConfigNode::As<std::vector<int>>() const {
  return ListOf<int>(*this, "integers");
}

template <>
std::vector<std::string> ConfigNode::As<std::vector<std::string>>() const {
  return ListOf<std::string>(*this, "strings");
}

template <>
Eigen::VectorXd ConfigNode::As<Eigen::VectorXd>() const {
  const std::vector<double> values = ListOf<double>(*this, "numbers");
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

template <>
Eigen::MatrixXd ConfigNode::As<Eigen::MatrixXd>() const {
  if (!IsSequence()) ThrowExpected("a matrix as a list of rows, e.g. [[1, 0], [0, 1]]");
  const std::vector<ConfigNode> rows = Elements();
  if (rows.empty()) return Eigen::MatrixXd(0, 0);
  Eigen::MatrixXd out;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (!rows[i].IsSequence()) {
      throw rows[i].Error("expected a matrix row as a list of numbers, got " +
                          Describe(rows[i].node_->node) +
                          " (write a matrix as a list of rows, e.g. [[1, 0], [0, 1]])");
    }
    const std::vector<double> row = ListOf<double>(rows[i], "numbers");
    if (i == 0) {
      out.resize(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(row.size()));
    } else if (static_cast<Eigen::Index>(row.size()) != out.cols()) {
      throw rows[i].Error("row " + std::to_string(i) + " has " + std::to_string(row.size()) +
                          " entries, expected " + std::to_string(out.cols()) + " as row 0");
    }
    for (std::size_t j = 0; j < row.size(); ++j) {
      out(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = row[j];
    }
  }
  return out;
}

fs::path ConfigNode::AsPath() const {
  const std::string text = As<std::string>();
  if (text.empty()) throw Error("expected a file path, got an empty string");
  const fs::path p(text);
  return p.is_relative() && !document_->directory.empty() ? document_->directory / p : p;
}

std::string ConfigNode::AsChoice(std::initializer_list<std::string_view> allowed) const {
  return AsChoice(std::vector<std::string_view>(allowed.begin(), allowed.end()));
}

std::string ConfigNode::AsChoice(const std::vector<std::string_view>& names) const {
  if (!IsScalar()) ThrowExpected("one of: " + JoinList(names));
  const std::string& value = Scalar();
  if (std::find(names.begin(), names.end(), value) == names.end()) {
    throw Error("expected one of: " + JoinList(names) + "; got '" + value + "'");
  }
  return value;
}

nlohmann::json ConfigNode::ToJson() const {
  switch (kind_) {
    case Kind::kNull:
      return nullptr;
    case Kind::kScalar: {
      if (!IsPlain(node_->node)) return Scalar();
      int i = 0;
      double d = 0.0;
      bool b = false;
      if (ParseInt(Scalar(), &i)) return i;
      if (ParseDouble(Scalar(), &d)) return d;
      if (ParseBool(Scalar(), &b)) return b;
      if (Scalar() == "null" || Scalar() == "~" || Scalar() == "Null" || Scalar() == "NULL") {
        return nullptr;
      }
      return Scalar();
    }
    case Kind::kSequence: {
      nlohmann::json out = nlohmann::json::array();
      for (const ConfigNode& e : Elements()) out.push_back(e.ToJson());
      return out;
    }
    case Kind::kMap: {
      nlohmann::json out = nlohmann::json::object();
      for (const std::string& key : Keys()) out[key] = (*this)[key].ToJson();
      return out;
    }
  }
  return nullptr;
}

}  // namespace ilc
