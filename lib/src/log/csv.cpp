// CSV logs: reading with std::from_chars, writing with std::to_chars (the
// shortest text that reads back to the same double).

#include <charconv>
#include <cmath>
#include <map>
#include <ostream>
#include <string_view>
#include <system_error>

#include "ilc/io/atomic_file.h"
#include "ilc/core/errors.h"
#include "log_internal.h"

namespace ilc::log_internal {

namespace {

// A cell or name as echoed in a message: whole up to 80 characters, else
// its first 60 and its length (a 2 MB cell must not make a 2 MB message).
std::string Excerpt(std::string_view text) {
  constexpr std::size_t kMax = 80, kHead = 60;
  if (text.size() <= kMax) return std::string(text);
  return std::string(text.substr(0, kHead)) + "... (" + std::to_string(text.size()) +
         " characters)";
}


std::string_view Trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

// Splits at ',' into trimmed fields; reuses `fields`' storage.
void Split(std::string_view line, std::vector<std::string_view>& fields) {
  fields.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      fields.push_back(Trim(line.substr(start)));
      return;
    }
    fields.push_back(Trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") text_.remove_prefix(3);  // UTF-8 byte order mark
  }
  // Next line without its end-of-line; false at the end of the text.
  bool Next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    std::size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    line = text_.substr(pos_, end - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = end + 1;
    ++number_;
    return true;
  }
  std::size_t number() const { return number_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t number_ = 0;
};

bool Blank(std::string_view line) { return Trim(line).empty(); }

}  // namespace

RawTable ReadCsv(const std::string& file) {
  std::string text;
  try {
    text = ReadTextFile(file);
  } catch (const std::runtime_error&) {
    throw InputError({file, 0, ""}, "cannot open the file for reading");
  }
  LineReader reader(text);
  std::string_view line;
  bool have_header = false;
  while (reader.Next(line)) {
    if (Blank(line) || Trim(line).front() == '#') continue;
    have_header = true;
    break;
  }
  if (!have_header) throw InputError({file, 0, ""}, "empty file: no header line with column names");

  RawTable raw;
  const std::size_t header_line = reader.number();
  std::vector<std::string_view> fields;
  Split(line, fields);
  std::map<std::string, std::size_t> seen;
  for (std::size_t j = 0; j < fields.size(); ++j) {
    std::string_view field = fields[j];
    std::string_view unit;
    const std::size_t open = field.find('[');
    if (open != std::string_view::npos || field.find(']') != std::string_view::npos) {
      if (open == std::string_view::npos || field.back() != ']' ||
          field.find(']') != field.size() - 1) {
        throw InputError({file, header_line, Excerpt(field)},
                         "malformed unit: expected 'name[unit]'");
      }
      unit = Trim(field.substr(open + 1, field.size() - open - 2));
      field = Trim(field.substr(0, open));
    }
    if (field.empty()) {
      throw InputError({file, header_line, ""},
                       "empty column name in column " + std::to_string(j + 1));
    }
    const std::string name(field);
    const auto [it, fresh] = seen.emplace(name, j);
    if (!fresh) {
      throw InputError({file, header_line, name}, "duplicate column name (columns " +
                                                      std::to_string(it->second + 1) + " and " +
                                                      std::to_string(j + 1) + ")");
    }
    raw.names.push_back(name);
    raw.units.emplace_back(unit);
  }
  const std::size_t columns = raw.names.size();

  // Rows are collected row-major, then copied into the column-major matrix.
  std::vector<double> values;
  values.reserve(columns * (text.size() / (8 * columns + 1) + 1));
  bool first = true;
  while (reader.Next(line)) {
    if (Blank(line)) continue;
    const std::size_t number = reader.number();
    if (first && Trim(line).front() == '#') {
      first = false;
      std::string_view units = Trim(line);
      units.remove_prefix(1);
      Split(units, fields);
      if (fields.size() != columns) {
        throw InputError({file, number, ""}, "units line has " + std::to_string(fields.size()) +
                                                 " fields, expected " + std::to_string(columns));
      }
      for (std::size_t j = 0; j < columns; ++j) {
        if (fields[j].empty()) continue;
        if (!raw.units[j].empty() && raw.units[j] != fields[j]) {
          throw InputError({file, number, raw.names[j]}, "unit '" + Excerpt(fields[j]) +
                                                             "' differs from '" + raw.units[j] +
                                                             "' in the header");
        }
        raw.units[j] = std::string(fields[j]);
      }
      continue;
    }
    first = false;
    Split(line, fields);
    if (fields.size() != columns) {
      throw InputError({file, number, ""}, "expected " + std::to_string(columns) +
                                               " fields, found " + std::to_string(fields.size()));
    }
    for (std::size_t j = 0; j < columns; ++j) {
      std::string_view field = fields[j];
      if (field.empty()) throw InputError({file, number, raw.names[j]}, "empty field");
      std::string_view digits = field;
      bool plus = false;
      if (digits.front() == '+') {
        digits.remove_prefix(1);
        plus = true;
      }
      double x = 0.0;
      auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), x);
      if (plus && !digits.empty() && digits.front() == '-') ec = std::errc::invalid_argument;
      if (ec == std::errc::result_out_of_range) {
        throw InputError({file, number, raw.names[j]},
                         "number out of range: '" + Excerpt(field) + "'");
      }
      if (ec != std::errc() || ptr != digits.data() + digits.size()) {
        throw InputError({file, number, raw.names[j]},
                         "not a number: '" + Excerpt(field) + "'");
      }
      if (!std::isfinite(x)) {
        throw InputError({file, number, raw.names[j]},
                         "not a finite number: '" + Excerpt(field) + "'");
      }
      values.push_back(x);
    }
    raw.lines.push_back(number);
  }
  if (raw.lines.empty()) {
    throw InputError({file, 0, ""},
                     "no data rows after the header (line " + std::to_string(header_line) + ")");
  }
  const auto rows = static_cast<Eigen::Index>(raw.lines.size());
  raw.data =
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          values.data(), rows, static_cast<Eigen::Index>(columns));
  return raw;
}

namespace {
void CheckCsvText(const std::string& text, const char* what, bool is_name) {
  ILC_CHECK_ARGUMENT(text.find_first_of(",[]\r\n") == std::string::npos, "WriteLog: ", what, " '",
                     text, "' contains one of , [ ] or a line break, which CSV cannot hold");
  ILC_CHECK_ARGUMENT(Trim(text).size() == text.size(), "WriteLog: ", what, " '", text,
                     "' has leading or trailing spaces, which CSV drops");
  if (is_name) {
    ILC_CHECK_ARGUMENT(!text.empty() && text.front() != '#', "WriteLog: column name '", text,
                       "' must not be empty or start with '#'");
  }
}
}  // namespace

void WriteCsv(const std::filesystem::path& path, const Log& log) {
  const auto& names = log.names();
  const auto& units = log.units();
  for (std::size_t j = 0; j < names.size(); ++j) {
    CheckCsvText(names[j], "column name", true);
    CheckCsvText(units[j], "unit", false);
  }
  WriteFileAtomically(path, [&](std::ostream& out) {
    std::string line;
    for (std::size_t j = 0; j < names.size(); ++j) {
      if (j > 0) line += ',';
      line += names[j];
      if (!units[j].empty()) line += '[' + units[j] + ']';
    }
    line += '\n';
    out << line;
    const Eigen::MatrixXd& data = log.data();
    char buffer[64];
    for (Eigen::Index k = 0; k < data.rows(); ++k) {
      line.clear();
      for (Eigen::Index j = 0; j < data.cols(); ++j) {
        const double x = data(k, j);
        ILC_CHECK_ARGUMENT(std::isfinite(x), "WriteLog(", path.string(), "): column '",
                           names[static_cast<std::size_t>(j)], "' sample ", k + 1, " is ", x,
                           "; logs hold finite values only");
        if (j > 0) line += ',';
        const auto result = std::to_chars(buffer, buffer + sizeof(buffer), x);
        line.append(buffer, result.ptr);
      }
      line += '\n';
      out << line;
    }
  });
}

}  // namespace ilc::log_internal
