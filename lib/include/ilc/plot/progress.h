#pragma once
// Progress of long work (trials, optimiser iterations, identification
// runs) reported on stderr.
//
//   ilc::ProgressReporter progress("identify", 20);
//   for (int k = 1; k <= 20; ++k) {
//     ...
//     progress.Update(k, "residual " + ilc::FormatScientific(residual));
//   }
//   progress.Finish();
//
// prints at most every ProgressOptions::min_interval_seconds (and once at
// the end) a line
//
//   identify: 12/20 iterations, residual 3.1e-04, elapsed 4.2 s, ~2.8 s left
//
// The estimate of the time left assumes the remaining items take as long
// as the done ones on average: elapsed * (total - done) / done. On a
// terminal each line overwrites the previous one (carriage return, the end
// padded with spaces) and Finish ends it with a newline; otherwise (a log
// file, a pipe, CI) every report is a whole line.

#include <Eigen/Core>
#include <functional>
#include <ostream>
#include <string>

namespace ilc {

/// How a ProgressReporter prints.
struct ProgressOptions {
  /// Minimum time between two printed reports, seconds (>= 0). The final
  /// report (done == total, or Finish) is always printed.
  double min_interval_seconds = 0.5;

  /// Print nothing (tests, library callers that report otherwise).
  bool quiet = false;

  /// What is counted, after "done/total": "iterations", "trials", ...
  std::string unit = "iterations";

  /// How lines end.
  enum class LineMode {
    kAuto,            ///< kCarriageReturn if `stream` is std::cerr and stderr is a terminal
    kCarriageReturn,  ///< overwrite the line in place; newline at Finish
    kNewLine,         ///< one whole line per report
  };
  LineMode line_mode = LineMode::kAuto;

  /// Where to print; nullptr: std::cerr.
  std::ostream* stream = nullptr;

  /// Monotonic time in seconds (any origin); empty: std::chrono::steady_clock.
  /// Tests inject a fake clock to make the output deterministic.
  std::function<double()> clock;

  /// False with the field and the violated condition in *why.
  bool IsValid(std::string* why) const;
};

/// "3.1e-04": value in scientific notation with `digits` digits after the
/// point (0..17), for status strings. "nan", "inf" and "-inf" as such.
std::string FormatScientific(double value, int digits = 1);

/// A duration for people: "4.2 s" below 60 s, "2 min 05 s" below an hour,
/// "1 h 02 min" above. Negative or non-finite: "?".
std::string FormatDuration(double seconds);

/// The report line (without line ending):
///   "<label>: <done>/<total> <unit>[, <status>], elapsed <t>[, ~<t> left]"
/// The time left is shown while 0 < done < total. With total <= 0 (unknown)
/// the count is "<done> <unit>" and no time left is shown. An empty status
/// is left out.
std::string FormatProgressLine(const std::string& label, Eigen::Index done, Eigen::Index total,
                               const std::string& unit, const std::string& status,
                               double elapsed_seconds);

/// Prints progress reports; see the file comment. Not thread-safe: call it
/// from the thread doing the work.
class ProgressReporter {
 public:
  /// Starts the clock.
  /// @param label  what is being done, e.g. "identify".
  /// @param total  number of items; <= 0 if unknown.
  /// @throws std::invalid_argument if !options.IsValid().
  ProgressReporter(std::string label, Eigen::Index total, ProgressOptions options = {});
  /// Ends a carriage-return line with a newline if Finish was not called.
  ~ProgressReporter();
  ProgressReporter(const ProgressReporter&) = delete;
  ProgressReporter& operator=(const ProgressReporter&) = delete;

  /// `done` items are finished (0 <= done, and done <= total when total is
  /// known); prints if min_interval_seconds have passed since the last
  /// report (or since the start) or done == total.
  /// @throws std::invalid_argument if done is out of range.
  void Update(Eigen::Index done, const std::string& status = "");

  /// Prints the final report (the last `done`, with `status` if not empty,
  /// else the last status) unless it was already printed, and ends the line.
  /// Further calls do nothing.
  void Finish(const std::string& status = "");

  /// Seconds since construction, by the options' clock.
  double Elapsed() const;
  /// Number of reports printed so far (0 when quiet).
  int reports() const { return reports_; }

 private:
  void Print(double now);

  std::string label_;
  Eigen::Index total_ = 0;
  ProgressOptions options_;
  std::ostream* out_ = nullptr;
  bool carriage_return_ = false;
  double start_ = 0.0;
  double last_report_ = 0.0;
  Eigen::Index done_ = 0;
  std::string status_;
  std::size_t last_length_ = 0;  // of the last carriage-return line
  bool final_printed_ = false;
  bool finished_ = false;
  bool line_open_ = false;  // a carriage-return line waits for its newline
  int reports_ = 0;
};

}  // namespace ilc
