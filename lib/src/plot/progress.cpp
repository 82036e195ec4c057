#include "ilc/plot/progress.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "ilc/core/errors.h"

namespace ilc {

namespace {
double SteadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

bool ProgressOptions::IsValid(std::string* why) const {
  if (!(min_interval_seconds >= 0.0) || !std::isfinite(min_interval_seconds)) {
    if (why != nullptr) {
      *why = "min_interval_seconds = " + std::to_string(min_interval_seconds) +
             " must be finite and >= 0";
    }
    return false;
  }
  return true;
}

std::string FormatScientific(double value, int digits) {
  ILC_CHECK_ARGUMENT(digits >= 0 && digits <= 17, "FormatScientific: digits = ", digits,
                     " must be in [0, 17]");
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, "%.*e", digits, value);
  return buffer;
}

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0.0) return "?";
  char buffer[48];
  // Round first so that 59.96 s shows as "1 min 00 s", not "60.0 s".
  if (std::round(seconds * 10.0) < 600.0) {
    std::snprintf(buffer, sizeof buffer, "%.1f s", seconds);
  } else if (std::round(seconds) < 3600.0) {
    const long total = std::lround(seconds);
    std::snprintf(buffer, sizeof buffer, "%ld min %02ld s", total / 60, total % 60);
  } else {
    const long minutes = std::lround(seconds / 60.0);
    std::snprintf(buffer, sizeof buffer, "%ld h %02ld min", minutes / 60, minutes % 60);
  }
  return buffer;
}

std::string FormatProgressLine(const std::string& label, Eigen::Index done, Eigen::Index total,
                               const std::string& unit, const std::string& status,
                               double elapsed_seconds) {
  // Built with a stream: GCC 12 warns (-Wrestrict, a false positive) on
  // chains of "literal" + std::string.
  std::ostringstream line;
  line << label << ": " << done;
  if (total > 0) line << "/" << total;
  if (!unit.empty()) line << " " << unit;
  if (!status.empty()) line << ", " << status;
  line << ", elapsed " << FormatDuration(elapsed_seconds);
  if (total > 0 && done > 0 && done < total) {
    const double left =
        elapsed_seconds * static_cast<double>(total - done) / static_cast<double>(done);
    line << ", ~" << FormatDuration(left) << " left";
  }
  return line.str();
}

ProgressReporter::ProgressReporter(std::string label, Eigen::Index total, ProgressOptions options)
    : label_(std::move(label)), total_(total), options_(std::move(options)) {
  std::string why;
  ILC_CHECK_ARGUMENT(options_.IsValid(&why), "ProgressReporter: ", why);
  if (!options_.clock) options_.clock = SteadySeconds;
  out_ = options_.stream != nullptr ? options_.stream : &std::cerr;
  switch (options_.line_mode) {
    case ProgressOptions::LineMode::kAuto:
      carriage_return_ = out_ == &std::cerr && isatty(STDERR_FILENO) == 1;
      break;
    case ProgressOptions::LineMode::kCarriageReturn:
      carriage_return_ = true;
      break;
    case ProgressOptions::LineMode::kNewLine:
      carriage_return_ = false;
      break;
  }
  start_ = options_.clock();
  last_report_ = start_;
}

ProgressReporter::~ProgressReporter() {
  if (line_open_) {
    *out_ << "\n";
    out_->flush();
  }
}

double ProgressReporter::Elapsed() const { return options_.clock() - start_; }

void ProgressReporter::Update(Eigen::Index done, const std::string& status) {
  ILC_CHECK_ARGUMENT(done >= 0 && (total_ <= 0 || done <= total_), "ProgressReporter '", label_,
                     "': done = ", done, " must be in [0, ", total_, "]");
  done_ = done;
  status_ = status;
  if (finished_ || options_.quiet) return;
  const double now = options_.clock();
  const bool final = total_ > 0 && done == total_;
  if (final ? !final_printed_ : now - last_report_ >= options_.min_interval_seconds) {
    Print(now);
    final_printed_ = final;
  }
}

void ProgressReporter::Finish(const std::string& status) {
  if (finished_) return;
  finished_ = true;
  if (options_.quiet) return;
  if (!status.empty()) {
    status_ = status;
    final_printed_ = false;
  }
  if (!final_printed_) Print(options_.clock());
  if (line_open_) {
    *out_ << "\n";
    out_->flush();
    line_open_ = false;
  }
}

void ProgressReporter::Print(double now) {
  const std::string line =
      FormatProgressLine(label_, done_, total_, options_.unit, status_, now - start_);
  if (carriage_return_) {
    *out_ << "\r" << line;
    // Blank out the rest of a longer previous line.
    if (line.size() < last_length_) *out_ << std::string(last_length_ - line.size(), ' ');
    last_length_ = line.size();
    line_open_ = true;
  } else {
    *out_ << line << "\n";
  }
  out_->flush();
  last_report_ = now;
  ++reports_;
}

}  // namespace ilc
