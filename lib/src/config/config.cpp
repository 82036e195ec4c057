#include "ilc/io/config.h"

#include <yaml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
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

namespace config_tree {

// One node of a parsed document, built from libyaml's events. An alias is
// the node its anchor names (shared, so "&a [*a]" is a cycle, which
// Validate refuses by depth).
struct Node {
  ConfigNode::Kind kind = ConfigNode::Kind::kNull;
  // False for a quoted scalar without a tag ("1.5", '2'): a string even if
  // it looks like a number. A plain or explicitly tagged one is true.
  bool plain = true;
  std::size_t line = 0;    // 1-based; 0 if unknown
  std::size_t column = 0;  // 1-based, in characters
  std::string scalar;
  std::vector<const Node*> items;                          // a sequence's
  std::vector<std::pair<const Node*, const Node*>> pairs;  // a map's, in order
};

}  // namespace config_tree

struct ConfigNode::Document {
  std::string file;
  fs::path directory;                   // for AsPath()
  std::deque<config_tree::Node> nodes;  // every node of the document
};

struct ConfigNode::Handle {
  const config_tree::Node* node = nullptr;
};

namespace {

constexpr int kMaxDepth = 64;
constexpr std::size_t kMaxNodes = 1000000;

using config_tree::Node;

const Node kNullNode{};

// A quoted scalar ("1.5", '2') is a string even if it looks like a number.
bool IsPlain(const Node& node) { return node.plain; }

std::string Describe(const Node& node) {
  switch (node.kind) {
    case ConfigNode::Kind::kScalar:
      return IsPlain(node) ? "'" + node.scalar + "'" : "string \"" + node.scalar + "\"";
    case ConfigNode::Kind::kSequence:
      return "a list";
    case ConfigNode::Kind::kMap:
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
// keys, over-long keys and values, depth and size (an alias inside its own
// anchor, "&a [*a]", is a cycle). `path` is the node's key path, for
// messages.
void Validate(const Node& node, const std::string& file, const std::string& path, int depth,
              std::size_t* count) {
  if (node.kind == ConfigNode::Kind::kScalar && node.scalar.size() > ConfigNode::kMaxScalarLength) {
    throw InputError({file, node.line, path}, TooLong(node.scalar.size()));
  }
  if (++*count > kMaxNodes) {
    throw InputError({file, 0, ""}, "document has more than 1000000 nodes (recursive aliases?)");
  }
  if (depth > kMaxDepth) {
    throw InputError({file, node.line, ""},
                     "document nested deeper than 64 levels (recursive alias?)");
  }
  if (node.kind == ConfigNode::Kind::kMap) {
    std::unordered_map<std::string, std::size_t> seen;
    for (const auto& [key, value] : node.pairs) {
      const std::size_t line = key->line;
      if (key->kind != ConfigNode::Kind::kScalar) {
        throw InputError({file, line, ""}, "map keys must be plain names, got " + Describe(*key));
      }
      if (key->scalar.size() > ConfigNode::kMaxScalarLength) {
        throw InputError({file, line, ""}, "a key of " + std::to_string(key->scalar.size()) +
                                               " characters, more than the " +
                                               std::to_string(ConfigNode::kMaxScalarLength) +
                                               " a configuration key or value may hold");
      }
      const auto [where, inserted] = seen.emplace(key->scalar, line);
      if (!inserted) {
        throw InputError({file, line, ""}, "duplicate key '" + key->scalar + "' (first at line " +
                                               std::to_string(where->second) + ")");
      }
      Validate(*value, file, JoinPath(path, key->scalar), depth + 1, count);
    }
  } else if (node.kind == ConfigNode::Kind::kSequence) {
    std::size_t i = 0;
    for (const Node* element : node.items) {
      Validate(*element, file, path + "[" + std::to_string(i++) + "]", depth + 1, count);
    }
  }
}

}  // namespace

ConfigNode::ConfigNode()
    : document_(std::make_shared<Document>()), node_(std::make_shared<Handle>(Handle{&kNullNode})) {}

ConfigNode::ConfigNode(std::shared_ptr<const Document> document, std::shared_ptr<const Handle> node,
                       std::string path, std::size_t line, std::size_t column)
    : document_(std::move(document)),
      node_(std::move(node)),
      kind_(node_->node->kind),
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

// The YAML parser is libyaml (0.2.x, event API), not yaml-cpp: yaml-cpp 0.7
// loops forever on some malformed text ("[1], 2", a tag of quotes before a
// flow map holding a quote and a ',') and on some valid text ("&a x\n,",
// one plain scalar), and refusing such forms one at a time before it never
// ended. libyaml's parser is a state machine without recursion, fuzzed in
// OSS-Fuzz for years; its events build the tree here (yaml-cpp only writes,
// config_write.cpp). Every input that made yaml-cpp loop (fuzz/corpus/config,
// tests/core/config_read_test.cpp) is refused by libyaml or reads as YAML
// says it should.

// Line and column (1-based, in characters) of byte `offset` of `text`.
std::pair<std::size_t, std::size_t> LineAndColumn(const std::string& text, std::size_t offset) {
  offset = std::min(offset, text.size());
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else if ((static_cast<unsigned char>(text[i]) & 0xC0) != 0x80) {
      ++column;  // a UTF-8 continuation byte is not a character of its own
    }
  }
  return {line, column};
}

// Byte offset of 1-based `line` and `column` (in characters) in `text`.
std::size_t OffsetOf(const std::string& text, std::size_t line, std::size_t column) {
  std::size_t i = 0;
  for (std::size_t l = 1; l < line && i < text.size(); ++i) {
    if (text[i] == '\n') ++l;
  }
  for (std::size_t c = 1; c < column && i < text.size(); ++c) {
    ++i;
    while (i < text.size() && (static_cast<unsigned char>(text[i]) & 0xC0) == 0x80) ++i;
  }
  return i;
}

[[noreturn]] void ThrowSyntaxError(const yaml_parser_t& parser, const std::string& text,
                                   const std::string& file_name) {
  const std::string problem = parser.problem != nullptr ? parser.problem : "invalid YAML";
  if (parser.error == YAML_MEMORY_ERROR) {
    throw InputError({file_name, 0, ""}, "YAML syntax error: the document does not fit in memory");
  }
  if (parser.error == YAML_READER_ERROR) {
    const auto [line, column] = LineAndColumn(text, parser.problem_offset);
    std::string detail;
    if (parser.problem_value >= 0) {
      char hex[32];
      std::snprintf(hex, sizeof hex, " (character 0x%02X)", parser.problem_value);
      detail = hex;
    }
    throw InputError({file_name, line, ""},
                     "YAML syntax error at column " + std::to_string(column) + ": " + problem + detail);
  }
  const std::size_t line = parser.problem_mark.line + 1;
  const std::size_t column = parser.problem_mark.column + 1;
  // libyaml's words for a second value after the document's root.
  std::string message = problem == "did not find expected <document start>"
                            ? "text after the document's value"
                            : problem;
  // A ',' the parser stopped at outside any flow collection: said so.
  const bool in_flow =
      parser.context != nullptr && std::string_view(parser.context).find("flow") != std::string_view::npos;
  const std::size_t at = OffsetOf(text, line, column);
  const bool comma = parser.error == YAML_PARSER_ERROR && !in_flow && at < text.size() &&
                     text[at] == ',';
  if (comma) {
    message = "',' outside a flow collection ([...] or {...})";
  } else if (parser.context != nullptr &&
             (parser.context_mark.line != parser.problem_mark.line ||
              parser.context_mark.column != parser.problem_mark.column)) {
    message += " (" + std::string(parser.context) + " from line " +
               std::to_string(parser.context_mark.line + 1) + ", column " +
               std::to_string(parser.context_mark.column + 1) + ")";
  }
  throw InputError({file_name, line, ""},
                   "YAML syntax error at column " + std::to_string(column) + ": " + message);
}

// Parses `text` with libyaml into `nodes`; returns the first document's
// root (nullptr if the text holds none) and the number of documents.
std::pair<const Node*, std::size_t> BuildTree(const std::string& text, const std::string& file_name,
                                              std::deque<Node>* nodes) {
  yaml_parser_t parser;
  if (yaml_parser_initialize(&parser) == 0) {
    throw InputError({file_name, 0, ""}, "YAML syntax error: the parser could not start");
  }
  yaml_event_t event;
  bool event_live = false;
  struct Cleanup {
    yaml_parser_t* parser;
    yaml_event_t* event;
    bool* event_live;
    ~Cleanup() {
      if (*event_live) yaml_event_delete(event);
      yaml_parser_delete(parser);
    }
  } cleanup{&parser, &event, &event_live};
  yaml_parser_set_input_string(&parser, reinterpret_cast<const unsigned char*>(text.data()),
                               text.size());
  yaml_parser_set_encoding(&parser, YAML_UTF8_ENCODING);

  struct Open {
    Node* node;
    const Node* key;  // a map's key waiting for its value
  };
  std::vector<Open> open;
  std::unordered_map<std::string, Node*> anchors;
  const Node* root = nullptr;
  std::size_t documents = 0;
  const auto make = [&](ConfigNode::Kind kind, const yaml_mark_t& mark,
                        const yaml_char_t* anchor) {
    Node& node = nodes->emplace_back();
    node.kind = kind;
    node.line = mark.line + 1;
    node.column = mark.column + 1;
    if (anchor != nullptr) anchors[reinterpret_cast<const char*>(anchor)] = &node;
    return &node;
  };
  const auto add = [&](const Node* node) {
    if (open.empty()) {
      if (documents == 1) root = node;
      return;
    }
    Open& parent = open.back();
    if (parent.node->kind == ConfigNode::Kind::kSequence) {
      parent.node->items.push_back(node);
    } else if (parent.key == nullptr) {
      parent.key = node;
    } else {
      parent.node->pairs.emplace_back(parent.key, node);
      parent.key = nullptr;
    }
  };
  for (bool done = false; !done;) {
    if (yaml_parser_parse(&parser, &event) == 0) ThrowSyntaxError(parser, text, file_name);
    event_live = true;
    switch (event.type) {
      case YAML_STREAM_END_EVENT:
        done = true;
        break;
      case YAML_DOCUMENT_START_EVENT:
        ++documents;
        anchors.clear();  // anchors do not reach into the next document
        break;
      case YAML_ALIAS_EVENT: {
        const std::string name = reinterpret_cast<const char*>(event.data.alias.anchor);
        const auto it = anchors.find(name);
        if (it == anchors.end()) {
          throw InputError({file_name, event.start_mark.line + 1, ""},
                           "YAML syntax error at column " +
                               std::to_string(event.start_mark.column + 1) + ": alias '*" + name +
                               "' names no anchor '&" + name + "' before it");
        }
        add(it->second);
        break;
      }
      case YAML_SCALAR_EVENT: {
        const auto& scalar = event.data.scalar;
        const std::string value(reinterpret_cast<const char*>(scalar.value), scalar.length);
        const bool plain_style = scalar.style == YAML_PLAIN_SCALAR_STYLE;
        // Untagged plain "", "~" and null are null (YAML 1.2 core schema).
        const bool null = plain_style && scalar.tag == nullptr &&
                          (value.empty() || value == "~" || value == "null" || value == "Null" ||
                           value == "NULL");
        Node* node =
            make(null ? ConfigNode::Kind::kNull : ConfigNode::Kind::kScalar, event.start_mark,
                 scalar.anchor);
        if (!null) node->scalar = value;
        // An explicit tag other than the non-specific "!" makes a quoted
        // scalar plain, as yaml-cpp's Tag() != "!" did.
        node->plain = scalar.tag != nullptr
                          ? std::string_view(reinterpret_cast<const char*>(scalar.tag)) != "!"
                          : plain_style;
        add(node);
        break;
      }
      case YAML_SEQUENCE_START_EVENT: {
        Node* node = make(ConfigNode::Kind::kSequence, event.start_mark,
                          event.data.sequence_start.anchor);
        add(node);
        open.push_back({node, nullptr});
        break;
      }
      case YAML_MAPPING_START_EVENT: {
        Node* node =
            make(ConfigNode::Kind::kMap, event.start_mark, event.data.mapping_start.anchor);
        add(node);
        open.push_back({node, nullptr});
        break;
      }
      case YAML_SEQUENCE_END_EVENT:
      case YAML_MAPPING_END_EVENT:
        if (!open.empty()) open.pop_back();
        break;
      default:
        break;
    }
    yaml_event_delete(&event);
    event_live = false;
  }
  return {root, documents};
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
// would refuse after the parser had read and copied all of it: refused here,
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
  auto document = std::make_shared<Document>();
  document->file = file_name;
  document->directory = fs::path(file_name).parent_path();
  const auto [root, documents] = BuildTree(text, file_name, &document->nodes);
  if (documents > 1) {
    throw InputError({file_name, 0, ""}, "expected one YAML document, found " +
                                             std::to_string(documents) + " (separated by '---')");
  }
  auto handle = std::make_shared<Handle>(Handle{root != nullptr ? root : &kNullNode});
  std::size_t count = 0;
  Validate(*handle->node, file_name, "", 0, &count);
  // A null carries no position of its own: the key's (or line 1) is used.
  const bool usable = handle->node->kind != Kind::kNull;
  const std::size_t line = usable ? handle->node->line : 1;
  const std::size_t column = usable ? handle->node->column : 1;
  return ConfigNode(std::move(document), std::move(handle), "", line, column);
}

ConfigNode ConfigNode::Child(const Handle& child, std::string path, std::size_t fallback_line,
                             std::size_t fallback_column) const {
  const Node& n = *child.node;
  const bool usable = n.kind != Kind::kNull && n.line > 0;
  return ConfigNode(document_, std::make_shared<Handle>(child), std::move(path),
                    usable ? n.line : fallback_line, usable ? n.column : fallback_column);
}

std::size_t ConfigNode::size() const {
  return IsMap() ? node_->node->pairs.size() : IsSequence() ? node_->node->items.size() : 0;
}

const std::string& ConfigNode::file() const { return document_->file; }

InputLocation ConfigNode::location() const { return {document_->file, line_, path_}; }

InputError ConfigNode::Error(const std::string& message) const {
  return InputError(location(), message);
}

void ConfigNode::ThrowExpected(const std::string& what) const {
  throw Error("expected " + what + ", got " + Describe(*node_->node));
}

void ConfigNode::ThrowOutOfRange(const std::string& condition) const {
  throw Error(condition + ", got " + node_->node->scalar);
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

const std::string& ConfigNode::Scalar() const { return node_->node->scalar; }

bool ConfigNode::Has(const std::string& key) const {
  if (!IsMap()) return false;
  for (const auto& pair : node_->node->pairs) {
    if (pair.first->scalar == key) return true;
  }
  return false;
}

ConfigNode ConfigNode::operator[](const std::string& key) const {
  if (!IsMap()) {
    if (path_.empty()) ThrowExpected("a map of key: value pairs");
    ThrowExpected("a map of key: value pairs (looking for key '" + key + "')");
  }
  for (const auto& [k, value] : node_->node->pairs) {
    if (k->scalar == key) return Child(Handle{value}, JoinPath(path_, key), k->line, k->column);
  }
  throw InputError({document_->file, line_, ""},
                   "missing required key '" + JoinPath(path_, key) + "'");
}

std::vector<std::string> ConfigNode::Keys() const {
  if (!IsMap()) ThrowExpected("a map of key: value pairs");
  std::vector<std::string> keys;
  keys.reserve(node_->node->pairs.size());
  for (const auto& pair : node_->node->pairs) keys.push_back(pair.first->scalar);
  return keys;
}

void ConfigNode::RequireOnlyKeys(std::initializer_list<std::string_view> allowed) const {
  RequireOnlyKeys(std::vector<std::string>(allowed.begin(), allowed.end()));
}

void ConfigNode::RequireOnlyKeys(const std::vector<std::string>& allowed) const {
  if (!IsMap()) ThrowExpected("a map of key: value pairs");
  for (const auto& pair : node_->node->pairs) {
    const std::string& key = pair.first->scalar;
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
        {document_->file, pair.first->line, ""},
        "unknown key '" + shown + "'" + hint +
            (names.empty() ? "; this map takes no keys" : "; expected one of: " + JoinList(names)));
  }
}

ConfigNode ConfigNode::Element(std::size_t i) const {
  if (!IsSequence()) ThrowExpected("a list");
  const std::vector<const Node*>& items = node_->node->items;
  if (i >= items.size()) {
    throw Error("expected at least " + std::to_string(i + 1) + " elements, got " +
                std::to_string(items.size()));
  }
  return Child(Handle{items[i]}, path_ + "[" + std::to_string(i) + "]", line_, column_);
}

std::vector<ConfigNode> ConfigNode::Elements() const {
  if (!IsSequence()) ThrowExpected("a list");
  std::vector<ConfigNode> out;
  out.reserve(node_->node->items.size());
  std::size_t i = 0;
  for (const Node* element : node_->node->items) {
    out.push_back(Child(Handle{element}, path_ + "[" + std::to_string(i) + "]", line_, column_));
    ++i;
  }
  return out;
}

template <>
double ConfigNode::As<double>() const {
  double value = 0.0;
  if (!IsScalar() || !IsPlain(*node_->node) || !ParseDouble(Scalar(), &value)) {
    ThrowExpected("a number");
  }
  return value;
}

template <>
int ConfigNode::As<int>() const {
  int value = 0;
  if (!IsScalar() || !IsPlain(*node_->node) || !ParseInt(Scalar(), &value)) {
    ThrowExpected("an integer");
  }
  return value;
}

template <>
bool ConfigNode::As<bool>() const {
  bool value = false;
  if (!IsScalar() || !IsPlain(*node_->node) || !ParseBool(Scalar(), &value)) {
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
                          Describe(*rows[i].node_->node) +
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
      if (!IsPlain(*node_->node)) return Scalar();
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
