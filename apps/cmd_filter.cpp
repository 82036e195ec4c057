// `ilc filter IN --out OUT --columns a,b --lowpass HZ --order K [--zero-phase]`:
// low-pass filters chosen columns of a log (Butterworth, second-order
// sections) and writes a new log with every other column unchanged.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "cli_checks.h"
#include "commands.h"
#include "ilc/core/errors.h"
#include "ilc/core/filter.h"
#include "ilc/io/log.h"
#include "ilc/io/paths.h"

namespace ilc::app {
namespace {
namespace fs = std::filesystem;

struct FilterOptions {
  std::string input;
  std::string output;
  std::string columns_text;          // "a,b" as given
  std::vector<std::string> columns;  // split
  double lowpass_hz = 0.0;
  int order = 2;
  bool zero_phase = false;
  std::string time_column = "t";
};

std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i > 0 ? ", " : "") + items[i];
  return out;
}

void CheckColumns(const FilterOptions& options, const Log& log) {
  for (std::size_t i = 0; i < options.columns.size(); ++i) {
    const std::string& name = options.columns[i];
    if (!log.Has(name)) {
      throw InputError({options.input, 0, ""}, "--columns: no column '" + name +
                                                   "' in the log; available: " + Join(log.names()));
    }
    if (name == log.time_column()) {
      throw InputError({options.input, 0, ""},
                       "--columns: '" + name + "' is the time column and cannot be filtered");
    }
    if (std::find(options.columns.begin(), options.columns.begin() + i, name) !=
        options.columns.begin() + i) {
      throw std::invalid_argument("--columns: column '" + name + "' is given twice");
    }
  }
}

std::vector<std::string> SplitColumns(const std::string& text) {
  std::vector<std::string> names;
  std::size_t begin = 0;
  while (true) {
    const std::size_t end = std::min(text.find(',', begin), text.size());
    std::string name = text.substr(begin, end - begin);
    const auto first = name.find_first_not_of(" \t");
    name = first == std::string::npos
               ? ""
               : name.substr(first, name.find_last_not_of(" \t") + 1 - first);
    if (name.empty()) {
      throw std::invalid_argument("--columns: empty column name in '" + text + "'");
    }
    names.push_back(name);
    if (end == text.size()) return names;
    begin = end + 1;
  }
}

void RunFilter(FilterOptions& options) {
  options.columns = SplitColumns(options.columns_text);
  // The format follows the extension; anything else would be written as
  // CSV under a name that says otherwise.
  const std::string extension = std::filesystem::path(options.output).extension().string();
  if (extension != ".csv" && extension != ".mat") {
    throw std::invalid_argument("--out " + options.output + ": expected a .csv or .mat file name" +
                                (extension.empty() ? std::string(" (no extension given)")
                                                   : ", got '" + extension + "'"));
  }
  if (SameFile(options.input, options.output)) {
    throw std::invalid_argument("--out " + options.output +
                                " is the input file; refusing to overwrite it, choose another "
                                "output path");
  }
  if (options.time_column.empty()) {
    throw std::invalid_argument("--time-column: expected a column name, got an empty string");
  }
  LogReadOptions read;
  read.time_column = options.time_column;
  Log log = ReadLog(options.input, read);
  CheckColumns(options, log);

  const double sample_time = log.SampleTime();
  const double sample_rate = 1.0 / sample_time;
  const double nyquist = 0.5 * sample_rate;
  if (!(options.lowpass_hz < nyquist)) {
    std::ostringstream message;
    message << "--lowpass " << options.lowpass_hz << " Hz must be below the Nyquist frequency "
            << nyquist << " Hz of the log (sample time " << sample_time << " s)";
    throw InputError({options.input, 0, ""}, message.str());
  }
  const SosFilter filter = ButterworthLowPass(options.order, options.lowpass_hz, sample_rate);
  if (options.zero_phase && log.NumSamples() <= filter.DefaultPadLength()) {
    throw InputError({options.input, 0, ""},
                     internal::Concat("--zero-phase needs more than ", filter.DefaultPadLength(),
                                      " samples for an order-", options.order,
                                      " filter (it extends the log at both ends by that many); "
                                      "the log has ",
                                      log.NumSamples(), ". Use a longer log, a lower --order or "
                                      "no --zero-phase"));
  }

  const Eigen::MatrixXd x = log.Gather(options.columns);
  const Eigen::MatrixXd y = options.zero_phase ? filter.FiltFilt(x) : filter.Filter(x);
  for (std::size_t j = 0; j < options.columns.size(); ++j) {
    log.SetColumn(options.columns[j], y.col(static_cast<Eigen::Index>(j)));
  }
  WriteLog(options.output, log);

  std::cout << "filtered " << Join(options.columns) << " of " << options.input << " ("
            << log.NumSamples() << " samples at " << sample_rate << " Hz) with a Butterworth "
            << "low-pass of order " << options.order << " at " << options.lowpass_hz << " Hz"
            << (options.zero_phase ? ", forward-backward (zero phase, magnitude squared)"
                                   : ", causal")
            << " -> " << options.output << "\n";
}

// "--lowpass: expected a frequency in Hz > 0, got '-3'".
CLI::Validator PositiveHz() {
  return NumberCheck([](double v) { return v > 0.0; }, "a frequency in Hz > 0", "HZ>0");
}

}  // namespace

void RegisterFilterCommand(CLI::App& app) {
  auto options = std::make_shared<FilterOptions>();
  CLI::App* cmd = app.add_subcommand(
      "filter",
      "Low-pass filter columns of a log (CSV or .mat) and write a new log; other columns are "
      "copied unchanged");
  cmd->add_option("input", options->input, "Input log (.csv or .mat)")->required();
  cmd->add_option("--out,-o", options->output, "Output log (.csv or .mat); never the input")
      ->required();
  // One comma separated value, split in RunFilter: a list option would also
  // swallow the positional input in "--columns a,b IN".
  cmd->add_option("--columns,-c", options->columns_text, "Columns to filter, comma separated")
      ->required();
  cmd->add_option("--lowpass", options->lowpass_hz,
                  "Butterworth cutoff (-3 dB) frequency in Hz, below the Nyquist frequency")
      ->required()
      ->check(PositiveHz());
  cmd->add_option("--order", options->order, "Butterworth filter order")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  cmd->add_flag("--zero-phase", options->zero_phase,
                "Filter forward and backward (no delay; the magnitude response is squared)");
  cmd->add_option("--time-column", options->time_column, "Name of the time column (seconds)")
      ->capture_default_str();
  cmd->callback([options] { RunFilter(*options); });
}

}  // namespace ilc::app
