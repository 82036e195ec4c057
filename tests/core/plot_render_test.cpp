// RenderFigure: PNG and SVG images made by gnuplot (size read back from the
// PNG header, legend text found in the SVG), kept scripts, the status when
// gnuplot is missing, and the messages for misuse.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "ilc/io/atomic_file.h"
#include "ilc/plot/plot.h"

namespace fs = std::filesystem;

namespace {

class ScratchDirectory {
 public:
  explicit ScratchDirectory(const std::string& name)
      : path_(fs::temp_directory_path() / ("ilc_plot_test_" + name)) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDirectory() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

ilc::PlotAxis Axis(const std::string& label, const std::string& unit) {
  return ilc::PlotAxis::Make(label, unit);
}

#define SKIP_WITHOUT_GNUPLOT()                                             \
  do {                                                                     \
    if (ilc::FindGnuplot().empty()) GTEST_SKIP() << "gnuplot not on PATH"; \
  } while (false)

// Tracking error and its RMS per trial: the two-panel figure of an ILC run.
ilc::Figure TwoPanels(Eigen::Index samples = 500) {
  ilc::Figure figure;
  figure.title = "ILC run";
  figure.width_px = 640;
  figure.height_px = 480;
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(samples, 0.0, 2.0);
  const Eigen::VectorXd e = (2.0 * std::numbers::pi * 3.0 * t).array().sin() * 1e-3;
  ilc::PlotPanel& error =
      figure.AddPanel("joint 1", Axis("time", "s"), Axis("tracking error", "rad"));
  error.AddLine("trial 1 error", t, e);
  error.AddLine("trial 2 error", t, 0.5 * e).color = "#d62728";
  ilc::PlotPanel& rms = figure.AddPanel("convergence", Axis("trial", ""), Axis("RMS error", "rad"));
  rms.y_axis.log_scale = true;
  const Eigen::VectorXd trial = Eigen::VectorXd::LinSpaced(10, 1.0, 10.0);
  const Eigen::VectorXd value = (-0.7 * trial.array()).exp();
  rms.AddScatter("RMS per trial", trial, value);
  return figure;
}

struct PngSize {
  std::uint32_t width = 0, height = 0;
};

std::uint32_t BigEndian(const std::string& bytes, std::size_t at) {
  std::uint32_t value = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    value = (value << 8) | static_cast<unsigned char>(bytes[at + i]);
  }
  return value;
}

// Width and height from the IHDR chunk, which must come first after the
// 8-byte signature: length (4) "IHDR" (4) width (4) height (4).
::testing::AssertionResult ReadPngSize(const fs::path& path, PngSize* size) {
  const std::string bytes = ilc::ReadTextFile(path);
  const std::string signature = "\x89PNG\r\n\x1a\n";
  if (bytes.size() < 24)
    return ::testing::AssertionFailure() << "only " << bytes.size() << " bytes";
  if (bytes.compare(0, 8, signature) != 0) {
    return ::testing::AssertionFailure() << "no PNG signature";
  }
  if (bytes.compare(12, 4, "IHDR") != 0) {
    return ::testing::AssertionFailure() << "first chunk is not IHDR";
  }
  size->width = BigEndian(bytes, 16);
  size->height = BigEndian(bytes, 20);
  return ::testing::AssertionSuccess();
}

std::string InvalidArgumentMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no std::invalid_argument)";
}

}  // namespace

TEST(PlotRender, TwoPanelPngHasTheRequestedPixelSize) {
  SKIP_WITHOUT_GNUPLOT();
  const ScratchDirectory dir("png");
  const fs::path out = dir.path() / "figures" / "run.png";  // parent is created
  ilc::PlotOptions options;
  options.quiet = true;
  const ilc::PlotSummary summary = ilc::RenderFigure(TwoPanels(), out, options);
  ASSERT_TRUE(summary.ok()) << summary.BriefReport();
  EXPECT_EQ(summary.points_given, 500 + 500 + 10);
  EXPECT_EQ(summary.points_plotted, 500 + 500 + 10);
  PngSize size;
  ASSERT_TRUE(ReadPngSize(out, &size));
  EXPECT_EQ(size.width, 640u);
  EXPECT_EQ(size.height, 480u);
  // No script or data left behind unless asked, and no temporary siblings.
  EXPECT_FALSE(fs::exists(dir.path() / "figures" / "run.gp"));
  EXPECT_EQ(std::distance(fs::directory_iterator(out.parent_path()), fs::directory_iterator()), 1);
}

TEST(PlotRender, SvgContainsTheLegendText) {
  SKIP_WITHOUT_GNUPLOT();
  const ScratchDirectory dir("svg");
  const fs::path out = dir.path() / "run.svg";
  ilc::Figure figure = TwoPanels();
  figure.width_px = 800;
  figure.height_px = 300;
  ilc::PlotOptions options;
  options.quiet = true;
  const ilc::PlotSummary summary = ilc::RenderFigure(figure, out, options);
  ASSERT_TRUE(summary.ok()) << summary.BriefReport();
  const std::string svg = ilc::ReadTextFile(out);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("width=\"800\""), std::string::npos);
  EXPECT_NE(svg.find("height=\"300\""), std::string::npos);
  for (const char* text : {"trial 1 error", "trial 2 error", "RMS per trial", "ILC run",
                           "tracking error [rad]", "time [s]"}) {
    EXPECT_NE(svg.find(text), std::string::npos) << text;
  }
}

TEST(PlotRender, KeptScriptReRendersTheSameFigure) {
  SKIP_WITHOUT_GNUPLOT();
  const ScratchDirectory dir("keep");
  const fs::path out = dir.path() / "error.svg";
  ilc::PlotOptions options;
  options.quiet = true;
  options.keep_script = true;
  const ilc::PlotSummary summary = ilc::RenderFigure(TwoPanels(50), out, options);
  ASSERT_TRUE(summary.ok()) << summary.BriefReport();
  EXPECT_EQ(summary.script, dir.path() / "error.gp");
  EXPECT_EQ(summary.data, dir.path() / "error.dat");
  ASSERT_TRUE(fs::exists(summary.script));
  // Three series -> three data blocks; the first panel's first line is
  // sin(0) at t = 0 written exactly.
  const std::string data = ilc::ReadTextFile(summary.data);
  EXPECT_EQ(data.rfind("# panel 1 'joint 1', series 'trial 1 error'\n0 0\n", 0), 0u);
  EXPECT_NE(data.find("# panel 2 'convergence', series 'RMS per trial'\n1 "), std::string::npos);
  // Running the kept script in its directory reproduces the image.
  const std::string first = ilc::ReadTextFile(out);
  fs::remove(out);
  const std::string command =
      "cd '" + dir.path().string() + "' && gnuplot error.gp > /dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0);
  EXPECT_EQ(ilc::ReadTextFile(out), first);
}

TEST(PlotRender, LongSeriesAreThinnedToMaxPoints) {
  SKIP_WITHOUT_GNUPLOT();
  const ScratchDirectory dir("thin");
  ilc::Figure figure;
  const Eigen::Index n = 100000;
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(n, 0.0, 400.0);
  Eigen::VectorXd y = (0.1 * t.array()).sin();
  y(54321) = 7.0;  // a single-sample spike must survive
  figure.AddPanel("long log", Axis("time", "s"), Axis("q", "rad")).AddLine("q_1", t, y);
  ilc::PlotOptions options;
  options.quiet = true;
  options.keep_script = true;
  options.max_points = 2000;
  const ilc::PlotSummary summary = ilc::RenderFigure(figure, dir.path() / "long.png", options);
  ASSERT_TRUE(summary.ok()) << summary.BriefReport();
  EXPECT_EQ(summary.points_given, n);
  EXPECT_LE(summary.points_plotted, 2000);
  EXPECT_GE(summary.points_plotted, 1000);
  const std::string data = ilc::ReadTextFile(summary.data);
  EXPECT_NE(data.find(" 7\n"), std::string::npos);
}

TEST(PlotRender, MissingGnuplotIsAStatusNotAnError) {
  const ScratchDirectory dir("missing");
  ilc::PlotOptions options;
  options.gnuplot = "ilc-no-such-gnuplot";
  options.quiet = true;
  const fs::path out = dir.path() / "run.png";
  const ilc::PlotSummary summary = ilc::RenderFigure(TwoPanels(), out, options);
  EXPECT_EQ(summary.status, ilc::PlotStatus::kGnuplotMissing);
  EXPECT_EQ(summary.message,
            "'ilc-no-such-gnuplot' not found on PATH (install gnuplot to get figures)");
  EXPECT_FALSE(fs::exists(out));

  // Not quiet: exactly one warning line on stderr.
  options.quiet = false;
  ::testing::internal::CaptureStderr();
  ilc::RenderFigure(TwoPanels(), out, options);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(err, "warning: plot " + out.string() +
                     " not written: 'ilc-no-such-gnuplot' not found on PATH (install gnuplot "
                     "to get figures)\n");
}

TEST(PlotRender, GnuplotErrorsAreReportedWithItsMessage) {
  SKIP_WITHOUT_GNUPLOT();
  const ScratchDirectory dir("fail");
  ilc::Figure figure = TwoPanels(20);
  figure.panels[0].series[0].color = "no-such-colour";  // gnuplot rejects it
  ilc::PlotOptions options;
  options.quiet = true;
  const fs::path out = dir.path() / "run.png";
  const ilc::PlotSummary summary = ilc::RenderFigure(figure, out, options);
  EXPECT_EQ(summary.status, ilc::PlotStatus::kGnuplotFailed);
  EXPECT_NE(summary.message.find("gnuplot exited with status"), std::string::npos)
      << summary.message;
  EXPECT_NE(summary.message.find("no-such-colour"), std::string::npos) << summary.message;
  EXPECT_FALSE(fs::exists(out));
}

TEST(PlotRender, NonFiniteAndNonPositiveOnLogAxesAreGaps) {
  SKIP_WITHOUT_GNUPLOT();
  const ScratchDirectory dir("gaps");
  ilc::Figure figure;
  Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(6, 1.0, 6.0);
  Eigen::VectorXd y(6);
  y << 1.0, 2.0, -1.0, std::nan(""), 5.0, 6.0;
  ilc::PlotPanel& panel = figure.AddPanel("", Axis("k", ""), Axis("r", ""));
  panel.y_axis.log_scale = true;
  panel.AddLine("r", x, y);
  ilc::PlotOptions options;
  options.quiet = true;
  options.keep_script = true;
  const ilc::PlotSummary summary = ilc::RenderFigure(figure, dir.path() / "gaps.png", options);
  ASSERT_TRUE(summary.ok()) << summary.BriefReport();
  EXPECT_EQ(summary.points_plotted, 4);
  EXPECT_EQ(ilc::ReadTextFile(summary.data), "# panel 1, series 'r'\n1 1\n2 2\n\n5 5\n6 6\n");
}

TEST(PlotRender, MismatchedSeriesLengthsNameTheSeries) {
  ilc::PlotPanel panel;
  EXPECT_EQ(InvalidArgumentMessage([&] {
              panel.AddLine("trial 3", Eigen::VectorXd::Zero(100), Eigen::VectorXd::Zero(99));
            }),
            "series 'trial 3': x has 100 points, y has 99");

  ilc::Figure figure = TwoPanels(10);
  figure.panels[1].series[0].x.resize(9);
  std::string why;
  EXPECT_FALSE(figure.IsValid(&why));
  EXPECT_EQ(why, "panel 2 'convergence', series 'RMS per trial': x has 9 points, y has 10");
  EXPECT_EQ(InvalidArgumentMessage([&] { ilc::RenderFigure(figure, "x.png"); }),
            "RenderFigure: panel 2 'convergence', series 'RMS per trial': x has 9 points, y "
            "has 10");
}

TEST(PlotRender, InvalidFiguresAndOptionsNameTheField) {
  auto why_of = [](const ilc::Figure& f) {
    std::string why;
    EXPECT_FALSE(f.IsValid(&why));
    return why;
  };
  ilc::Figure f = TwoPanels(10);
  f.width_px = 8;
  EXPECT_EQ(why_of(f), "width_px = 8 must be in [16, 20000]");
  f = TwoPanels(10);
  f.panels[1].y_axis.min = 0.0;
  EXPECT_EQ(why_of(f), "panel 2 'convergence', y axis: min = 0 must be > 0 on a log scale");
  f = TwoPanels(10);
  f.panels[0].x_axis.min = 2.0;
  f.panels[0].x_axis.max = 1.0;
  EXPECT_EQ(why_of(f), "panel 1 'joint 1', x axis: min = 2 must be < max = 1");
  f = TwoPanels(10);
  f.panels[0].series.clear();
  EXPECT_EQ(why_of(f), "panel 1 'joint 1': no series");
  EXPECT_EQ(why_of(ilc::Figure{}), "the figure has no panels");

  EXPECT_EQ(InvalidArgumentMessage([] { ilc::RenderFigure(TwoPanels(10), "x.pdf"); }),
            "RenderFigure: x.pdf: the extension must be .png or .svg, got '.pdf'");
  ilc::PlotOptions options;
  options.max_points = 3;
  EXPECT_EQ(InvalidArgumentMessage([&] { ilc::RenderFigure(TwoPanels(10), "x.png", options); }),
            "RenderFigure: PlotOptions: max_points = 3 must be 0 or >= 4");
}

TEST(PlotThin, KeepsEndsAndExtremesWithinMaxPoints) {
  const Eigen::Index n = 10001;
  Eigen::VectorXd y = Eigen::VectorXd::Zero(n);
  y(1234) = 3.0;
  y(8765) = -2.0;
  const std::vector<Eigen::Index> keep = ilc::ThinForPlot(y, 100);
  EXPECT_LE(keep.size(), 100u);
  EXPECT_EQ(keep.front(), 0);
  EXPECT_EQ(keep.back(), n - 1);
  EXPECT_TRUE(std::is_sorted(keep.begin(), keep.end()));
  EXPECT_EQ(std::adjacent_find(keep.begin(), keep.end()), keep.end());  // no duplicates
  EXPECT_NE(std::find(keep.begin(), keep.end(), 1234), keep.end());
  EXPECT_NE(std::find(keep.begin(), keep.end(), 8765), keep.end());

  // A monotone ramp in 49 buckets of ~204 samples: each bucket keeps its
  // first (min) and last (max) sample, so the ramp's range is exact.
  const Eigen::VectorXd ramp = Eigen::VectorXd::LinSpaced(n, 0.0, 1.0);
  const std::vector<Eigen::Index> r = ilc::ThinForPlot(ramp, 100);
  EXPECT_EQ(r.size(), 2u + 2u * 49u);

  // Short series: everything.
  EXPECT_EQ(ilc::ThinForPlot(Eigen::VectorXd::Zero(7), 100).size(), 7u);
  EXPECT_EQ(ilc::ThinForPlot(ramp, 0).size(), static_cast<std::size_t>(n));
}

TEST(PlotThin, GapsSurviveThinning) {
  Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(1000, 0.0, 1.0);
  y.segment(500, 3).setConstant(std::nan(""));
  const std::vector<Eigen::Index> keep = ilc::ThinForPlot(y, 50);
  EXPECT_LE(keep.size(), 50u);
  EXPECT_NE(std::find(keep.begin(), keep.end(), 500), keep.end());
}
