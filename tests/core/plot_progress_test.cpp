// ProgressReporter: the report line (ETA = elapsed * (total - done) / done),
// the throttling by an injected clock, whole lines vs carriage return, quiet.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "ilc/plot/progress.h"

namespace {

// A clock the test sets by hand.
struct FakeClock {
  double now = 100.0;  // any origin
};

ilc::ProgressOptions Options(FakeClock* clock, std::ostream* out,
                             ilc::ProgressOptions::LineMode mode) {
  ilc::ProgressOptions options;
  options.clock = [clock] { return clock->now; };
  options.stream = out;
  options.line_mode = mode;
  return options;
}

}  // namespace

TEST(ProgressFormat, LineWithStatusAndTimeLeft) {
  // 12 of 20 done in 4.2 s: 8 left at 0.35 s each = 2.8 s.
  EXPECT_EQ(ilc::FormatProgressLine("identify", 12, 20, "iterations", "residual 3.1e-04", 4.2),
            "identify: 12/20 iterations, residual 3.1e-04, elapsed 4.2 s, ~2.8 s left");
  // 1 of 3 in 30 s: 60 s left.
  EXPECT_EQ(ilc::FormatProgressLine("ilc", 1, 3, "trials", "", 30.0),
            "ilc: 1/3 trials, elapsed 30.0 s, ~1 min 00 s left");
  // Nothing done yet, all done, unknown total: no estimate.
  EXPECT_EQ(ilc::FormatProgressLine("a", 0, 5, "iterations", "", 1.0),
            "a: 0/5 iterations, elapsed 1.0 s");
  EXPECT_EQ(ilc::FormatProgressLine("a", 5, 5, "iterations", "cost 2", 9.75),
            "a: 5/5 iterations, cost 2, elapsed 9.8 s");
  EXPECT_EQ(ilc::FormatProgressLine("a", 7, 0, "samples", "", 0.5), "a: 7 samples, elapsed 0.5 s");
  // 3 of 1000 in 12 s: 997 * 4 s = 3988 s = 66.47 min.
  EXPECT_EQ(ilc::FormatProgressLine("sim", 3, 1000, "trials", "", 12.0),
            "sim: 3/1000 trials, elapsed 12.0 s, ~1 h 06 min left");
}

TEST(ProgressFormat, DurationsAndNumbers) {
  EXPECT_EQ(ilc::FormatDuration(0.0), "0.0 s");
  EXPECT_EQ(ilc::FormatDuration(59.94), "59.9 s");
  EXPECT_EQ(ilc::FormatDuration(59.96), "1 min 00 s");  // rounded before choosing the unit
  EXPECT_EQ(ilc::FormatDuration(125.4), "2 min 05 s");
  EXPECT_EQ(ilc::FormatDuration(3599.6), "1 h 00 min");
  EXPECT_EQ(ilc::FormatDuration(7384.0), "2 h 03 min");
  EXPECT_EQ(ilc::FormatDuration(-1.0), "?");
  EXPECT_EQ(ilc::FormatDuration(std::numeric_limits<double>::infinity()), "?");
  EXPECT_EQ(ilc::FormatScientific(3.14159e-4), "3.1e-04");
  EXPECT_EQ(ilc::FormatScientific(-12346.0, 3), "-1.235e+04");
  EXPECT_EQ(ilc::FormatScientific(std::nan("")), "nan");
  EXPECT_EQ(ilc::FormatScientific(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(ProgressReporter, PrintsAtMostEveryIntervalAndAtTheEnd) {
  FakeClock clock;
  std::ostringstream out;
  ilc::ProgressReporter progress("fit", 4,
                                 Options(&clock, &out, ilc::ProgressOptions::LineMode::kNewLine));
  clock.now += 0.2;
  progress.Update(1, "r 1");  // 0.2 s after the start: too early
  clock.now += 0.4;
  progress.Update(2, "r 2");  // 0.6 s: printed
  clock.now += 0.3;
  progress.Update(3, "r 3");  // 0.3 s after the last report: too early
  clock.now += 0.1;
  progress.Update(4, "r 4");  // the last item: always printed
  progress.Finish();          // already printed: nothing more
  EXPECT_EQ(out.str(),
            "fit: 2/4 iterations, r 2, elapsed 0.6 s, ~0.6 s left\n"
            "fit: 4/4 iterations, r 4, elapsed 1.0 s\n");
  EXPECT_EQ(progress.reports(), 2);
  EXPECT_DOUBLE_EQ(progress.Elapsed(), 1.0);
}

TEST(ProgressReporter, FinishPrintsTheLastStateOnce) {
  FakeClock clock;
  std::ostringstream out;
  {
    ilc::ProgressReporter progress("tune", 0,
                                   Options(&clock, &out, ilc::ProgressOptions::LineMode::kNewLine));
    clock.now += 0.1;
    progress.Update(3, "cost 5");  // too early, unknown total
    clock.now += 0.1;
    progress.Finish();
    progress.Finish();
    progress.Update(4);  // after Finish: silent
  }
  EXPECT_EQ(out.str(), "tune: 3 iterations, cost 5, elapsed 0.2 s\n");
}

TEST(ProgressReporter, CarriageReturnOverwritesAndPadsShorterLines) {
  FakeClock clock;
  std::ostringstream out;
  ilc::ProgressOptions options =
      Options(&clock, &out, ilc::ProgressOptions::LineMode::kCarriageReturn);
  options.unit = "trials";
  options.min_interval_seconds = 0.0;
  {
    ilc::ProgressReporter progress("ilc", 2, options);
    clock.now += 1.0;
    progress.Update(1, "rms 1.0e-03 rad");
    clock.now += 1.0;
    progress.Update(2);
  }  // the destructor ends the line
  const std::string first = "ilc: 1/2 trials, rms 1.0e-03 rad, elapsed 1.0 s, ~1.0 s left";
  const std::string second = "ilc: 2/2 trials, elapsed 2.0 s";
  EXPECT_EQ(out.str(),
            "\r" + first + "\r" + second + std::string(first.size() - second.size(), ' ') + "\n");
}

TEST(ProgressReporter, QuietPrintsNothing) {
  FakeClock clock;
  std::ostringstream out;
  ilc::ProgressOptions options = Options(&clock, &out, ilc::ProgressOptions::LineMode::kNewLine);
  options.quiet = true;
  ilc::ProgressReporter progress("x", 2, options);
  clock.now += 5.0;
  progress.Update(1);
  progress.Update(2);
  progress.Finish("done");
  EXPECT_EQ(out.str(), "");
  EXPECT_EQ(progress.reports(), 0);
}

TEST(ProgressReporter, MisuseNamesTheValue) {
  FakeClock clock;
  std::ostringstream out;
  ilc::ProgressReporter progress("fit", 4,
                                 Options(&clock, &out, ilc::ProgressOptions::LineMode::kNewLine));
  try {
    progress.Update(5);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "ProgressReporter 'fit': done = 5 must be in [0, 4]");
  }
  ilc::ProgressOptions bad;
  bad.min_interval_seconds = -1.0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_EQ(why, "min_interval_seconds = -1.000000 must be finite and >= 0");
}
