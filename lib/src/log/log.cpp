#include "ilc/io/log.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "ilc/core/errors.h"
#include "log_internal.h"

namespace ilc {

namespace log_internal {
std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += ", ";
    out += names[i];
  }
  return out;
}
}  // namespace log_internal

using log_internal::JoinNames;

// ---------------------------------------------------------------- Log

Log::Log(std::vector<std::string> names, std::vector<std::string> units, Eigen::MatrixXd data,
         std::string time_column)
    : names_(std::move(names)),
      units_(std::move(units)),
      data_(std::move(data)),
      time_column_(std::move(time_column)) {
  ILC_CHECK_ARGUMENT(units_.size() == names_.size(), "Log: ", names_.size(), " names but ",
                     units_.size(), " units");
  ILC_CHECK_ARGUMENT(static_cast<Eigen::Index>(names_.size()) == data_.cols(),
                     "Log: ", names_.size(), " names but data has ", data_.cols(), " columns");
  std::set<std::string> seen;
  for (const std::string& name : names_) {
    ILC_CHECK_ARGUMENT(!name.empty(), "Log: empty column name");
    ILC_CHECK_ARGUMENT(seen.insert(name).second, "Log: duplicate column name '", name, "'");
  }
  ILC_CHECK_ARGUMENT(seen.count(time_column_) == 1, "Log: time column '", time_column_,
                     "' is not among the columns (", JoinNames(names_), ")");
}

Log Log::WithUniformTime(Eigen::Index samples, double sample_time, double start,
                         const std::string& time_column) {
  ILC_CHECK_ARGUMENT(samples >= 1, "Log::WithUniformTime: samples must be >= 1, got ", samples);
  ILC_CHECK_ARGUMENT(sample_time > 0.0 && std::isfinite(sample_time),
                     "Log::WithUniformTime: sample_time must be finite and > 0, got ", sample_time);
  ILC_CHECK_ARGUMENT(std::isfinite(start), "Log::WithUniformTime: start must be finite");
  Eigen::MatrixXd t(samples, 1);
  for (Eigen::Index k = 0; k < samples; ++k) t(k, 0) = start + static_cast<double>(k) * sample_time;
  return Log({time_column}, {"s"}, std::move(t), time_column);
}

bool Log::Has(const std::string& name) const {
  return std::find(names_.begin(), names_.end(), name) != names_.end();
}

Eigen::Index Log::ColumnIndex(const std::string& name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  ILC_CHECK_ARGUMENT(it != names_.end(), "no column '", name, "' in log",
                     source_.empty() ? "" : " ", source_, "; available: ", JoinNames(names_));
  return static_cast<Eigen::Index>(it - names_.begin());
}

Eigen::MatrixXd::ConstColXpr Log::Column(const std::string& name) const {
  return data_.col(ColumnIndex(name));
}

const std::string& Log::Unit(const std::string& name) const {
  return units_[static_cast<std::size_t>(ColumnIndex(name))];
}

Eigen::MatrixXd::ConstColXpr Log::Time() const {
  ILC_CHECK_ARGUMENT(!names_.empty(), "Log::Time: the log is empty");
  return Column(time_column_);
}

Eigen::MatrixXd Log::Gather(const std::vector<std::string>& names) const {
  Eigen::MatrixXd out(NumSamples(), static_cast<Eigen::Index>(names.size()));
  for (std::size_t j = 0; j < names.size(); ++j) {
    out.col(static_cast<Eigen::Index>(j)) = Column(names[j]);
  }
  return out;
}

double Log::SampleTime() const {
  ILC_CHECK_ARGUMENT(NumSamples() >= 2, "Log::SampleTime: need at least 2 samples, the log",
                     source_.empty() ? "" : " ", source_, " has ", NumSamples());
  const auto t = Time();
  return (t(t.size() - 1) - t(0)) / static_cast<double>(t.size() - 1);
}

void Log::AddColumn(const std::string& name, const std::string& unit,
                    const Eigen::Ref<const Eigen::VectorXd>& values) {
  ILC_CHECK_ARGUMENT(!name.empty(), "Log::AddColumn: empty column name");
  ILC_CHECK_ARGUMENT(!Has(name), "Log::AddColumn: column '", name, "' exists already");
  ILC_CHECK_ARGUMENT(!names_.empty(), "Log::AddColumn: the log has no time column yet");
  ILC_CHECK_ARGUMENT(values.size() == NumSamples(), "Log::AddColumn: column '", name, "' has ",
                     values.size(), " samples, the log has ", NumSamples());
  data_.conservativeResize(Eigen::NoChange, data_.cols() + 1);
  data_.col(data_.cols() - 1) = values;
  names_.push_back(name);
  units_.push_back(unit);
}

void Log::SetColumn(const std::string& name, const Eigen::Ref<const Eigen::VectorXd>& values) {
  const Eigen::Index j = ColumnIndex(name);
  ILC_CHECK_ARGUMENT(values.size() == NumSamples(), "Log::SetColumn: column '", name, "' needs ",
                     NumSamples(), " samples, got ", values.size());
  data_.col(j) = values;
}

// ---------------------------------------------------------------- options

bool LogReadOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& message) {
    if (why != nullptr) *why = message;
    return false;
  };
  if (time_column.empty()) return fail("time_column: must not be empty");
  if (!(sample_time >= 0.0) || !std::isfinite(sample_time)) {
    return fail("sample_time: must be finite and >= 0 (0: the file has a time column), got " +
                std::to_string(sample_time));
  }
  if (!(sampling_tolerance >= 0.0)) {
    return fail("sampling_tolerance: must be >= 0 (infinity accepts any step), got " +
                std::to_string(sampling_tolerance));
  }
  std::set<std::string> seen;
  for (const std::string& c : columns) {
    if (c.empty()) return fail("columns: empty name");
    if (!seen.insert(c).second) return fail("columns: '" + c + "' is listed twice");
  }
  for (const auto& [from, to] : rename) {
    if (to.empty()) return fail("rename: '" + from + "' is renamed to an empty name");
  }
  for (const auto& [name, factor] : scale) {
    if (!std::isfinite(factor)) return fail("scale: factor of '" + name + "' is not finite");
  }
  return true;
}

bool LogCompatibilityOptions::IsValid(std::string* why) const {
  if (!(sample_time_tolerance >= 0.0)) {
    if (why != nullptr) *why = "sample_time_tolerance: must be >= 0";
    return false;
  }
  return true;
}

// ---------------------------------------------------------------- reading

namespace {

bool HasMatExtension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".mat";
}

// Where sample k is, for messages: the CSV line, or "sample k+1" in .mat.
struct SampleWhere {
  std::size_t line;
  std::string text;
};
SampleWhere Where(const log_internal::RawTable& raw, Eigen::Index k) {
  if (!raw.lines.empty()) {
    const std::size_t line = raw.lines[static_cast<std::size_t>(k)];
    return {line, "line " + std::to_string(line)};
  }
  return {0, "sample " + std::to_string(k + 1)};
}

std::string Number(double x) {
  std::ostringstream os;
  os.precision(10);
  os << x;
  return os.str();
}

void CheckTime(const std::string& file, const log_internal::RawTable& raw,
               const Eigen::Ref<const Eigen::VectorXd>& t, const std::string& name,
               double tolerance) {
  const Eigen::Index n = t.size();
  for (Eigen::Index k = 1; k < n; ++k) {
    if (!(t(k) > t(k - 1))) {
      const SampleWhere here = Where(raw, k), before = Where(raw, k - 1);
      throw InputError({file, here.line, name}, "time not strictly increasing: " + Number(t(k)) +
                                                    " at " + here.text + " after " +
                                                    Number(t(k - 1)) + " at " + before.text);
    }
  }
  if (std::isinf(tolerance)) return;
  // The median step, so that one dropped or doubled sample is reported as
  // such instead of shifting the expected step.
  std::vector<double> steps(static_cast<std::size_t>(n - 1));
  for (Eigen::Index k = 1; k < n; ++k) steps[static_cast<std::size_t>(k - 1)] = t(k) - t(k - 1);
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2),
                   steps.end());
  const double h = steps[steps.size() / 2];
  for (Eigen::Index k = 1; k < n; ++k) {
    const double step = t(k) - t(k - 1);
    if (std::abs(step - h) > tolerance * h) {
      const SampleWhere here = Where(raw, k), before = Where(raw, k - 1);
      throw InputError({file, here.line, name},
                       "non-uniform sampling: step " + Number(step) + " from " + before.text +
                           " to " + here.text + ", expected " + Number(h) +
                           " (relative tolerance " + Number(tolerance) + ")");
    }
  }
}

}  // namespace

Log ReadLog(const std::filesystem::path& path, const LogReadOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "ReadLog: invalid LogReadOptions: ", why);
  const std::string file = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError({file, 0, ""},
                     std::filesystem::exists(path, ec) ? "not a regular file" : "no such file");
  }
  log_internal::RawTable raw = HasMatExtension(path)
                                   ? log_internal::ReadMat(file, options.mat_variable)
                                   : log_internal::ReadCsv(file);
  const Eigen::Index n = raw.data.rows();
  if (n < 2) {
    throw InputError({file, 0, ""}, "need at least 2 samples, found " + std::to_string(n));
  }

  auto index_of = [&raw](const std::string& name) -> Eigen::Index {
    const auto it = std::find(raw.names.begin(), raw.names.end(), name);
    return it == raw.names.end() ? -1 : static_cast<Eigen::Index>(it - raw.names.begin());
  };
  // `what` says what the column was asked for, in the user's terms.
  auto require = [&](const std::string& name, const char* what) {
    if (index_of(name) < 0) {
      throw InputError({file, 0, name}, std::string("no such column") + what +
                                            "; available: " + JoinNames(raw.names));
    }
  };

  // Time first (existing or made from sample_time), then the selection.
  Eigen::Index time_index = index_of(options.time_column);
  const bool made_time = time_index < 0;
  if (made_time) {
    if (options.sample_time <= 0.0) {
      throw InputError({file, 0, options.time_column},
                       "no such column to read the time from (name the log's time column, "
                       "or give its sample time if it has none); available: " +
                           JoinNames(raw.names));
    }
    raw.names.push_back(options.time_column);
    raw.units.push_back("s");
    raw.data.conservativeResize(Eigen::NoChange, raw.data.cols() + 1);
    for (Eigen::Index k = 0; k < n; ++k) {
      raw.data(k, raw.data.cols() - 1) = static_cast<double>(k) * options.sample_time;
    }
    time_index = raw.data.cols() - 1;
  }
  for (const std::string& c : options.columns) require(c, " to read");
  for (const auto& entry : options.rename) require(entry.first, " to rename");
  for (const auto& entry : options.scale) require(entry.first, " to scale");
  for (const auto& entry : options.units) require(entry.first, " to give a unit");

  std::vector<Eigen::Index> keep;
  if (options.columns.empty()) {
    if (made_time) {
      keep.push_back(time_index);  // a made time column goes first
      for (Eigen::Index j = 0; j + 1 < raw.data.cols(); ++j) keep.push_back(j);
    } else {
      for (Eigen::Index j = 0; j < raw.data.cols(); ++j) keep.push_back(j);
    }
  } else {
    keep.push_back(time_index);
    for (const std::string& c : options.columns) {
      if (c != options.time_column) keep.push_back(index_of(c));
    }
  }

  std::vector<std::string> names, units;
  Eigen::MatrixXd data(n, static_cast<Eigen::Index>(keep.size()));
  std::map<std::string, std::string> origin;  // new name -> file name
  std::string time_name = options.time_column;
  for (std::size_t j = 0; j < keep.size(); ++j) {
    const std::size_t src = static_cast<std::size_t>(keep[j]);
    const std::string& file_name = raw.names[src];
    const auto renamed = options.rename.find(file_name);
    const std::string name = renamed == options.rename.end() ? file_name : renamed->second;
    const auto [it, fresh] = origin.emplace(name, file_name);
    if (!fresh) {
      throw InputError({file, 0, name}, "two columns named '" + name + "' after renaming ('" +
                                            it->second + "' and '" + file_name + "')");
    }
    if (keep[j] == time_index) time_name = name;
    const auto unit = options.units.find(file_name);
    units.push_back(unit == options.units.end() ? raw.units[src] : unit->second);
    names.push_back(name);
    const auto factor = options.scale.find(file_name);
    data.col(static_cast<Eigen::Index>(j)) =
        raw.data.col(keep[j]) * (factor == options.scale.end() ? 1.0 : factor->second);
  }
  const Eigen::Index t_out =
      static_cast<Eigen::Index>(std::find(names.begin(), names.end(), time_name) - names.begin());
  CheckTime(file, raw, data.col(t_out), options.time_column, options.sampling_tolerance);

  Log log(std::move(names), std::move(units), std::move(data), time_name);
  log.set_source(file);
  return log;
}

// ---------------------------------------------------------------- writing

void WriteLog(const std::filesystem::path& path, const Log& log) {
  ILC_CHECK_ARGUMENT(log.NumColumns() > 0, "WriteLog(", path.string(), "): the log is empty");
  if (HasMatExtension(path)) {
    log_internal::WriteMat(path, log);
  } else {
    log_internal::WriteCsv(path, log);
  }
}

// ---------------------------------------------------------------- layouts

LogLayout LayoutOf(const Log& log) {
  LogLayout layout;
  layout.samples = log.NumSamples();
  layout.sample_time = log.SampleTime();
  layout.columns = log.names();
  layout.units = log.units();
  return layout;
}

namespace {
// Message and the column it concerns ("" if none).
std::pair<std::string, std::string> Mismatch(const LogLayout& expected, const LogLayout& actual,
                                             const LogCompatibilityOptions& options) {
  if (actual.samples != expected.samples) {
    return {
        std::to_string(actual.samples) + " samples, expected " + std::to_string(expected.samples),
        ""};
  }
  if (!(std::abs(actual.sample_time - expected.sample_time) <=
        options.sample_time_tolerance * std::abs(expected.sample_time))) {
    return {"sample time " + Number(actual.sample_time) + " s, expected " +
                Number(expected.sample_time) + " s",
            ""};
  }
  for (const std::string& c : expected.columns) {
    if (std::find(actual.columns.begin(), actual.columns.end(), c) == actual.columns.end()) {
      return {"missing column '" + c + "'", c};
    }
  }
  if (options.exact_columns) {
    for (const std::string& c : actual.columns) {
      if (std::find(expected.columns.begin(), expected.columns.end(), c) ==
          expected.columns.end()) {
        return {"unexpected column '" + c + "'", c};
      }
    }
    if (actual.columns != expected.columns) {
      return {"columns in order " + JoinNames(actual.columns) + ", expected " +
                  JoinNames(expected.columns),
              ""};
    }
  }
  if (options.check_units && !expected.units.empty() && !actual.units.empty()) {
    for (std::size_t i = 0; i < expected.columns.size() && i < expected.units.size(); ++i) {
      const auto it = std::find(actual.columns.begin(), actual.columns.end(), expected.columns[i]);
      const std::size_t j = static_cast<std::size_t>(it - actual.columns.begin());
      if (j >= actual.units.size()) continue;
      const std::string& ue = expected.units[i];
      const std::string& ua = actual.units[j];
      if (!ue.empty() && !ua.empty() && ue != ua) {
        return {"column '" + expected.columns[i] + "' in " + ua + ", expected " + ue,
                expected.columns[i]};
      }
    }
  }
  return {"", ""};
}
}  // namespace

std::string DescribeMismatch(const LogLayout& expected, const LogLayout& actual,
                             const LogCompatibilityOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "DescribeMismatch: invalid options: ", why);
  return Mismatch(expected, actual, options).first;
}

void CheckCompatible(const LogLayout& expected, const Log& actual,
                     const LogCompatibilityOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "CheckCompatible: invalid options: ", why);
  if (actual.NumSamples() < 2) {
    throw InputError({actual.source(), 0, ""}, "log has " + std::to_string(actual.NumSamples()) +
                                                   " samples, expected " +
                                                   std::to_string(expected.samples));
  }
  const auto [message, column] = Mismatch(expected, LayoutOf(actual), options);
  if (!message.empty()) {
    throw InputError({actual.source(), 0, column}, "log does not match: " + message);
  }
}

void CheckCompatible(const Log& expected, const Log& actual,
                     const LogCompatibilityOptions& options) {
  CheckCompatible(LayoutOf(expected), actual, options);
}

}  // namespace ilc
