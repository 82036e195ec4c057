#pragma once
// Figures rendered with gnuplot.
//
// A Figure is a plain description: a title, a size in pixels and one or
// more panels (subplots, laid out in a grid of `columns` columns, filled
// row by row). A panel has a title, an x and a y axis (label, unit, linear
// or logarithmic, optional fixed range) and one or more series. A series
// is an x and a y vector of equal length drawn as a line, as points
// (scatter) or both, with a legend label.
//
// RenderFigure writes the series to a data file and a gnuplot script into a
// fresh temporary directory, runs `gnuplot` there and moves the image into
// place atomically (WriteFileAtomically: a previous image is replaced only
// by a complete new one). The format follows the output's extension:
// .png (terminal pngcairo when gnuplot has it, png otherwise) or .svg.
//
// Plots are a by-product of a run, never its purpose: except for misuse of
// the API (std::invalid_argument), RenderFigure does not throw. When
// gnuplot is not on PATH, fails, times out or the image cannot be written,
// the returned PlotSummary says so and a one-line warning goes to stderr
// (unless PlotOptions::quiet), and the caller carries on.
//
// With PlotOptions::keep_script the data and script are also written next
// to the image as <stem>.dat and <stem>.gp; the script refers to them by
// file name, so `cd <dir> && gnuplot <stem>.gp` re-renders <stem>.png after
// restyling. The data file holds one gnuplot data block per series (blocks
// separated by two blank lines, `index i` in the script, i = 0, 1, ... in
// panel order then series order), each preceded by a comment naming the
// panel and the series; columns are x and y.
//
// Long series are thinned for plotting only (see ThinForPlot): a 100k
// sample log renders in a fraction of a second and still shows its peaks.

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ilc {

/// How a series is drawn.
enum class SeriesStyle {
  kLines,        ///< a polyline through the points
  kPoints,       ///< markers only (scatter)
  kLinesPoints,  ///< both
};

/// One curve of a panel.
struct PlotSeries {
  /// Legend text; empty: the series has no legend entry. Printed as given
  /// (no gnuplot "enhanced text" markup, so q_1 shows as q_1).
  std::string label;
  /// Abscissae, any unit (that of the panel's x axis). Same size as y.
  Eigen::VectorXd x;
  /// Ordinates, unit of the panel's y axis. Non-finite values (and values
  /// <= 0 on a logarithmic axis) are not drawn: a line has a gap there.
  Eigen::VectorXd y;
  SeriesStyle style = SeriesStyle::kLines;
  /// Line width in gnuplot units (1 = thin), > 0.
  double line_width = 1.5;
  /// Marker size for kPoints/kLinesPoints in gnuplot units, > 0.
  double point_size = 0.6;
  /// Colour as gnuplot accepts it after `lc rgb`, e.g. "#1f77b4" or "red";
  /// empty: gnuplot's default cycle. Must not contain a quote.
  std::string color;
};

/// One axis of a panel.
struct PlotAxis {
  /// Quantity, e.g. "time", "tracking error".
  std::string label;
  /// Unit, e.g. "s", "rad"; shown as "label [unit]" when not empty.
  std::string unit;
  /// Logarithmic scale (base 10).
  bool log_scale = false;
  /// Fixed range ends in axis units; unset ends are chosen by gnuplot.
  /// With log_scale, set ends must be > 0.
  std::optional<double> min;
  std::optional<double> max;

  /// "label [unit]", "label" or "[unit]" (or "").
  std::string Text() const;

  /// An axis with automatic range: PlotAxis::Make("time", "s").
  static PlotAxis Make(const std::string& label, const std::string& unit = "",
                       bool log_scale = false);
};

/// One subplot.
struct PlotPanel {
  std::string title;
  PlotAxis x_axis;
  PlotAxis y_axis;
  /// At least one series with at least one point.
  std::vector<PlotSeries> series;
  /// Draw grid lines at the major tics.
  bool grid = true;
  /// Legend placement as gnuplot's `set key` understands it ("top right",
  /// "bottom left", "outside right", ...); empty: no legend.
  std::string legend = "top right";

  /// Appends a line series and returns it (to set style or colour).
  /// @throws std::invalid_argument naming the label if x and y differ in size.
  PlotSeries& AddLine(const std::string& label, const Eigen::Ref<const Eigen::VectorXd>& x,
                      const Eigen::Ref<const Eigen::VectorXd>& y);
  /// Appends a scatter (kPoints) series and returns it.
  /// @throws std::invalid_argument naming the label if x and y differ in size.
  PlotSeries& AddScatter(const std::string& label, const Eigen::Ref<const Eigen::VectorXd>& x,
                         const Eigen::Ref<const Eigen::VectorXd>& y);
};

/// A whole image.
struct Figure {
  /// Title above all panels; empty: none.
  std::string title;
  /// Image size in pixels (PNG) or SVG user units (1 px), each in [16, 20000].
  int width_px = 1000;
  int height_px = 700;
  /// Panels in a grid with this many columns (>= 1), filled row by row;
  /// rows = ceil(panels / columns).
  int columns = 1;
  /// Font of all text, as gnuplot's terminals take it ("name,size").
  std::string font = "sans,10";
  std::vector<PlotPanel> panels;

  /// Appends an empty panel with these axes and returns it.
  PlotPanel& AddPanel(const std::string& title, const PlotAxis& x_axis, const PlotAxis& y_axis);

  /// True if the figure can be rendered; otherwise *why (if not null)
  /// names the panel and series and the violated condition, e.g.
  /// "panel 2 'joint 2', series 'trial 3': x has 100 points, y has 99".
  bool IsValid(std::string* why) const;
};

/// How RenderFigure runs gnuplot.
struct PlotOptions {
  /// Series longer than this are thinned to at most this many points
  /// (ThinForPlot); >= 4. 0 disables thinning.
  Eigen::Index max_points = 4000;

  /// Also write <stem>.dat and <stem>.gp next to the image (see the file
  /// comment).
  bool keep_script = false;

  /// The gnuplot executable: a name looked up on PATH, or a path.
  std::string gnuplot = "gnuplot";

  /// gnuplot is killed after this many seconds (> 0) and the plot reported
  /// as failed.
  double timeout_seconds = 60.0;

  /// No warning on stderr when the figure could not be made (the summary
  /// still says why).
  bool quiet = false;

  /// False with the field and the violated condition in *why.
  bool IsValid(std::string* why) const;
};

/// Outcome of RenderFigure.
enum class PlotStatus {
  kNotRun,          ///< RenderFigure has not run
  kWritten,         ///< the image (and, if asked, script and data) was written
  kGnuplotMissing,  ///< gnuplot was not found; nothing was written
  kGnuplotFailed,   ///< gnuplot exited with an error or timed out; message has its stderr
  kWriteFailed,     ///< the image, script or data could not be written to the destination
};

/// "not run", "written", "gnuplot missing", "gnuplot failed", "write failed".
const char* ToString(PlotStatus status);

struct PlotSummary {
  PlotStatus status = PlotStatus::kNotRun;
  /// Empty when written; otherwise why not (one line).
  std::string message;
  /// The image path as requested.
  std::filesystem::path output;
  /// <stem>.gp and <stem>.dat next to the image if keep_script, else empty.
  std::filesystem::path script;
  std::filesystem::path data;
  /// Points written to the data file, over all series (after thinning).
  Eigen::Index points_plotted = 0;
  /// Points given, over all series.
  Eigen::Index points_given = 0;
  /// Wall time of the whole call, seconds.
  double seconds = 0.0;

  bool ok() const { return status == PlotStatus::kWritten; }
  /// One line, e.g. "plot out/error.png: written, 4000 of 100000 points, 0.21 s".
  std::string BriefReport() const;
};

/// Renders `figure` to `output` (.png or .svg, any case; missing parent
/// directories are created). See the file comment for the files involved
/// and for when a warning is printed instead of an exception.
/// @throws std::invalid_argument if !figure.IsValid(), !options.IsValid()
///         or the extension is neither .png nor .svg.
PlotSummary RenderFigure(const Figure& figure, const std::filesystem::path& output,
                         const PlotOptions& options = {});

/// The full path of `gnuplot` (a name searched on PATH, or a path that
/// must be an executable file), or an empty path if there is none.
std::filesystem::path FindGnuplot(const std::string& gnuplot = "gnuplot");

/// Indices (increasing) of the samples of y to draw so that a series of
/// y.size() points is shown by at most max_points of them: the first and
/// the last sample, and in each of (max_points - 2) / 2 equal buckets of
/// consecutive samples the ones with the smallest and the largest finite
/// y (min-max thinning: the envelope and every extreme survive, unlike
/// taking every k-th sample). A bucket with a non-finite y also keeps its
/// first non-finite sample, so gaps stay visible. All indices when
/// y.size() <= max_points or max_points == 0.
/// @throws std::invalid_argument if 0 < max_points < 4.
std::vector<Eigen::Index> ThinForPlot(const Eigen::Ref<const Eigen::VectorXd>& y,
                                      Eigen::Index max_points);

}  // namespace ilc
