#include "ilc/plot/plot.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "ilc/io/atomic_file.h"
#include "ilc/core/errors.h"

extern char** environ;

namespace ilc {
namespace fs = std::filesystem;

namespace {

constexpr int kMinPixels = 16;
constexpr int kMaxPixels = 20000;

// gnuplot single-quoted string: no escapes inside, a quote is doubled.
// Line breaks cannot appear in such a string and become spaces.
std::string Quote(const std::string& text) {
  std::string out = "'";
  for (const char c : text) {
    if (c == '\'') {
      out += "''";
    } else if (c == '\n' || c == '\r') {
      out += ' ';
    } else {
      out += c;
    }
  }
  out += "'";
  return out;
}

std::string SeriesName(const PlotSeries& series, std::size_t index) {
  if (!series.label.empty()) return "series '" + series.label + "'";
  return "series " + std::to_string(index + 1);
}

std::string PanelName(const PlotPanel& panel, std::size_t index) {
  std::string name = "panel " + std::to_string(index + 1);
  if (!panel.title.empty()) name += " '" + panel.title + "'";
  return name;
}

std::string Number(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

bool CheckAxis(const PlotAxis& axis, const std::string& where, std::string* why) {
  auto fail = [&](const std::string& text) {
    if (why != nullptr) *why = where + ": " + text;
    return false;
  };
  for (const auto* end : {&axis.min, &axis.max}) {
    if (!end->has_value()) continue;
    const char* name = end == &axis.min ? "min" : "max";
    if (!std::isfinite(**end)) return fail(std::string(name) + " must be finite");
    if (axis.log_scale && **end <= 0.0) {
      return fail(std::string(name) + " = " + Number(**end) + " must be > 0 on a log scale");
    }
  }
  if (axis.min && axis.max && !(*axis.min < *axis.max)) {
    return fail("min = " + Number(*axis.min) + " must be < max = " + Number(*axis.max));
  }
  return true;
}

// Characters allowed in text passed to gnuplot unquoted (the legend
// placement) or inside quotes where a quote would end the string.
bool IsPlainWords(const std::string& text) {
  return std::all_of(text.begin(), text.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == ' ' || c == ',' || c == '.' ||
           c == '-' || c == '+';
  });
}

std::string RangeText(const PlotAxis& axis) {
  return "[" + (axis.min ? Number(*axis.min) : std::string("*")) + ":" +
         (axis.max ? Number(*axis.max) : std::string("*")) + "]";
}

// The y values as drawn: values that cannot be shown (non-finite, or
// <= 0 on a log axis, for x or y) become NaN so that thinning and
// writing treat them as gaps.
Eigen::VectorXd DrawableY(const PlotSeries& series, const PlotPanel& panel) {
  Eigen::VectorXd y = series.y;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    const double xi = series.x(i);
    if (!std::isfinite(xi) || (panel.x_axis.log_scale && xi <= 0.0) ||
        (panel.y_axis.log_scale && y(i) <= 0.0)) {
      y(i) = nan;
    }
  }
  return y;
}

struct Rendered {
  std::string script;
  std::string data;
  Eigen::Index points_plotted = 0;
  Eigen::Index points_given = 0;
};

Rendered Compose(const Figure& figure, const std::string& stem, const std::string& extension,
                 const PlotOptions& options) {
  Rendered r;
  std::ostringstream gp;
  std::ostringstream dat;
  const std::string image = stem + extension;
  const std::string data_file = stem + ".dat";
  const std::string size = std::to_string(figure.width_px) + "," + std::to_string(figure.height_px);
  const std::string font = Quote(figure.font);

  gp << "# " << image << ": " << (figure.title.empty() ? "figure" : figure.title) << "\n"
     << "# Re-render in this directory with: gnuplot " << stem << ".gp\n"
     << "# Data: " << data_file << ", one block per series (index 0, 1, ...).\n";
  if (extension == ".svg") {
    gp << "set terminal svg size " << size << " noenhanced font " << font
       << " background '#ffffff'\n";
  } else {
    gp << "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
       << "  set terminal pngcairo size " << size << " noenhanced font " << font << "\n"
       << "} else {\n"
       << "  set terminal png size " << size << " noenhanced\n"
       << "}\n";
  }
  gp << "set output " << Quote(image) << "\n";
  const std::size_t rows = (figure.panels.size() + static_cast<std::size_t>(figure.columns) - 1) /
                           static_cast<std::size_t>(figure.columns);
  gp << "set multiplot layout " << rows << "," << figure.columns << " rowsfirst";
  if (!figure.title.empty()) gp << " title " << Quote(figure.title);
  gp << "\n";

  int block = 0;
  for (std::size_t p = 0; p < figure.panels.size(); ++p) {
    const PlotPanel& panel = figure.panels[p];
    gp << "\n# " << PanelName(panel, p) << "\n"
       << "set title " << Quote(panel.title) << "\n"
       << "set xlabel " << Quote(panel.x_axis.Text()) << "\n"
       << "set ylabel " << Quote(panel.y_axis.Text()) << "\n"
       << "unset logscale\n";
    if (panel.x_axis.log_scale) gp << "set logscale x 10\n";
    if (panel.y_axis.log_scale) gp << "set logscale y 10\n";
    gp << "set xrange " << RangeText(panel.x_axis) << "\n"
       << "set yrange " << RangeText(panel.y_axis) << "\n"
       << (panel.grid ? "set grid\n" : "unset grid\n");
    if (panel.legend.empty()) {
      gp << "unset key\n";
    } else {
      gp << "set key " << panel.legend << "\n";
    }
    gp << "plot ";
    for (std::size_t s = 0; s < panel.series.size(); ++s) {
      const PlotSeries& series = panel.series[s];
      const Eigen::VectorXd y = DrawableY(series, panel);
      const std::vector<Eigen::Index> keep = ThinForPlot(y, options.max_points);
      r.points_given += series.y.size();

      if (block > 0) dat << "\n\n";
      dat << "# " << PanelName(panel, p) << ", " << SeriesName(series, s) << "\n";
      bool any = false;
      bool gap = false;  // one blank line per run of undrawable samples
      for (const Eigen::Index i : keep) {
        if (!std::isfinite(y(i))) {
          gap = any;
          continue;
        }
        if (gap) dat << "\n";
        gap = false;
        dat << Number(series.x(i)) << " " << Number(y(i)) << "\n";
        any = true;
        ++r.points_plotted;
      }
      // An empty block would merge with the separators around it.
      if (!any) dat << "NaN NaN\n";

      if (s > 0) gp << ", \\\n     ";
      gp << (s == 0 ? Quote(data_file) : std::string("''")) << " index " << block
         << " using 1:2 with ";
      switch (series.style) {
        case SeriesStyle::kLines:
          gp << "lines";
          break;
        case SeriesStyle::kPoints:
          gp << "points pt 7";
          break;
        case SeriesStyle::kLinesPoints:
          gp << "linespoints pt 7";
          break;
      }
      gp << " lw " << Number(series.line_width);
      if (series.style != SeriesStyle::kLines) gp << " ps " << Number(series.point_size);
      if (!series.color.empty()) gp << " lc rgb " << Quote(series.color);
      if (series.label.empty()) {
        gp << " notitle";
      } else {
        gp << " title " << Quote(series.label);
      }
      ++block;
    }
    gp << "\n";
  }
  gp << "\nunset multiplot\nset output\n";
  r.script = gp.str();
  r.data = dat.str();
  return r;
}

// A fresh private directory, removed with everything in it.
class TemporaryDirectory {
 public:
  TemporaryDirectory() {
    std::string pattern = (fs::temp_directory_path() / "ilc_plot_XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) {
      throw std::runtime_error("cannot create a temporary directory " + pattern + ": " +
                               std::strerror(errno));
    }
    path_ = pattern;
  }
  ~TemporaryDirectory() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TemporaryDirectory(const TemporaryDirectory&) = delete;
  TemporaryDirectory& operator=(const TemporaryDirectory&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// The last lines of gnuplot's output, whitespace collapsed, for a message.
std::string Tail(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::string compact;
    bool space = false;
    for (const char c : line) {
      if (std::isspace(static_cast<unsigned char>(c))) {
        space = !compact.empty();
      } else {
        if (space) compact += ' ';
        compact += c;
        space = false;
      }
    }
    if (!compact.empty() && compact != "^") lines.push_back(compact);
  }
  std::string out;
  const std::size_t first = lines.size() > 3 ? lines.size() - 3 : 0;
  for (std::size_t i = first; i < lines.size(); ++i) {
    if (!out.empty()) out += " | ";
    out += lines[i];
  }
  if (out.size() > 400) out = out.substr(0, 400) + "...";
  return out.empty() ? std::string("no output") : out;
}

struct RunResult {
  bool ok = false;
  std::string message;
};

// Runs `gnuplot -e "cd '<dir>'" <dir>/<script>` with stdout and stderr in
// <dir>/gnuplot.log, killing it after the timeout.
RunResult RunGnuplot(const fs::path& gnuplot, const fs::path& dir, const std::string& script,
                     double timeout_seconds) {
  RunResult result;
  const std::string program = gnuplot.string();
  const std::string cd = "cd " + Quote(dir.string());
  const std::string script_path = (dir / script).string();
  const std::string log_path = (dir / "gnuplot.log").string();

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::vector<char*> argv = {const_cast<char*>(program.c_str()), const_cast<char*>("-e"),
                             const_cast<char*>(cd.c_str()), const_cast<char*>(script_path.c_str()),
                             nullptr};
  pid_t pid = 0;
  const int spawn_error =
      posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawn_error != 0) {
    result.message = "cannot start " + program + ": " + std::strerror(spawn_error);
    return result;
  }

  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(timeout_seconds));
  int status = 0;
  bool timed_out = false;
  for (;;) {
    const pid_t done = waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) {
      result.message = std::string("waiting for gnuplot failed: ") + std::strerror(errno);
      return result;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }

  std::string output;
  try {
    output = ReadTextFile(log_path);
  } catch (const std::exception&) {
  }
  if (timed_out) {
    result.message = "gnuplot did not finish within " + Number(timeout_seconds) + " s";
  } else if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    result.message =
        (WIFEXITED(status) ? "gnuplot exited with status " + std::to_string(WEXITSTATUS(status))
                           : std::string("gnuplot was killed by a signal")) +
        ": " + Tail(output);
  } else {
    result.ok = true;
  }
  return result;
}

std::string LowerExtension(const fs::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

}  // namespace

std::string PlotAxis::Text() const {
  if (unit.empty()) return label;
  if (label.empty()) return "[" + unit + "]";
  return label + " [" + unit + "]";
}

PlotAxis PlotAxis::Make(const std::string& label, const std::string& unit, bool log_scale) {
  PlotAxis axis;
  axis.label = label;
  axis.unit = unit;
  axis.log_scale = log_scale;
  return axis;
}

PlotSeries& PlotPanel::AddLine(const std::string& label, const Eigen::Ref<const Eigen::VectorXd>& x,
                               const Eigen::Ref<const Eigen::VectorXd>& y) {
  ILC_CHECK_ARGUMENT(x.size() == y.size(), "series '", label, "': x has ", x.size(),
                     " points, y has ", y.size());
  PlotSeries& s = series.emplace_back();
  s.label = label;
  s.x = x;
  s.y = y;
  return s;
}

PlotSeries& PlotPanel::AddScatter(const std::string& label,
                                  const Eigen::Ref<const Eigen::VectorXd>& x,
                                  const Eigen::Ref<const Eigen::VectorXd>& y) {
  PlotSeries& s = AddLine(label, x, y);
  s.style = SeriesStyle::kPoints;
  return s;
}

PlotPanel& Figure::AddPanel(const std::string& title, const PlotAxis& x_axis,
                            const PlotAxis& y_axis) {
  PlotPanel& panel = panels.emplace_back();
  panel.title = title;
  panel.x_axis = x_axis;
  panel.y_axis = y_axis;
  return panel;
}

bool Figure::IsValid(std::string* why) const {
  auto fail = [why](const std::string& text) {
    if (why != nullptr) *why = text;
    return false;
  };
  using Field = std::pair<const char*, int>;
  for (const auto& [name, value] : {Field{"width_px", width_px}, Field{"height_px", height_px}}) {
    if (value < kMinPixels || value > kMaxPixels) {
      return fail(std::string(name) + " = " + std::to_string(value) + " must be in [" +
                  std::to_string(kMinPixels) + ", " + std::to_string(kMaxPixels) + "]");
    }
  }
  if (columns < 1) return fail("columns = " + std::to_string(columns) + " must be >= 1");
  if (font.find('\'') != std::string::npos) return fail("font must not contain a quote");
  if (panels.empty()) return fail("the figure has no panels");
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const PlotPanel& panel = panels[p];
    const std::string where = PanelName(panel, p);
    if (panel.series.empty()) return fail(where + ": no series");
    if (!IsPlainWords(panel.legend)) {
      return fail(where + ": legend '" + panel.legend +
                  "' must be gnuplot key placement words (e.g. \"top right\")");
    }
    if (!CheckAxis(panel.x_axis, where + ", x axis", why)) return false;
    if (!CheckAxis(panel.y_axis, where + ", y axis", why)) return false;
    for (std::size_t s = 0; s < panel.series.size(); ++s) {
      const PlotSeries& series = panel.series[s];
      const std::string at = where + ", " + SeriesName(series, s);
      if (series.x.size() != series.y.size()) {
        return fail(at + ": x has " + std::to_string(series.x.size()) + " points, y has " +
                    std::to_string(series.y.size()));
      }
      if (series.y.size() == 0) return fail(at + ": no points");
      if (!(series.line_width > 0.0) || !std::isfinite(series.line_width)) {
        return fail(at + ": line_width = " + Number(series.line_width) + " must be > 0");
      }
      if (!(series.point_size > 0.0) || !std::isfinite(series.point_size)) {
        return fail(at + ": point_size = " + Number(series.point_size) + " must be > 0");
      }
      if (series.color.find('\'') != std::string::npos) {
        return fail(at + ": color must not contain a quote");
      }
    }
  }
  return true;
}

bool PlotOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& text) {
    if (why != nullptr) *why = text;
    return false;
  };
  if (max_points != 0 && max_points < 4) {
    return fail("max_points = " + std::to_string(max_points) + " must be 0 or >= 4");
  }
  if (gnuplot.empty()) return fail("gnuplot must name an executable");
  if (!(timeout_seconds > 0.0)) {
    return fail("timeout_seconds = " + Number(timeout_seconds) + " must be > 0");
  }
  return true;
}

const char* ToString(PlotStatus status) {
  switch (status) {
    case PlotStatus::kNotRun:
      return "not run";
    case PlotStatus::kWritten:
      return "written";
    case PlotStatus::kGnuplotMissing:
      return "gnuplot missing";
    case PlotStatus::kGnuplotFailed:
      return "gnuplot failed";
    case PlotStatus::kWriteFailed:
      return "write failed";
  }
  return "unknown";
}

std::string PlotSummary::BriefReport() const {
  std::ostringstream os;
  os << "plot " << output.string() << ": " << ToString(status);
  if (status == PlotStatus::kWritten) {
    os << ", " << points_plotted << " of " << points_given << " points";
  } else if (!message.empty()) {
    os << " (" << message << ")";
  }
  char seconds_text[32];
  std::snprintf(seconds_text, sizeof seconds_text, "%.2f", seconds);
  os << ", " << seconds_text << " s";
  return os.str();
}

fs::path FindGnuplot(const std::string& gnuplot) {
  auto executable = [](const fs::path& p) {
    std::error_code ec;
    return fs::is_regular_file(p, ec) && access(p.c_str(), X_OK) == 0;
  };
  if (gnuplot.empty()) return {};
  if (gnuplot.find('/') != std::string::npos) {
    return executable(gnuplot) ? fs::path(gnuplot) : fs::path();
  }
  const char* path_env = std::getenv("PATH");
  const std::string path_list = path_env != nullptr ? path_env : "/usr/bin:/bin";
  std::size_t begin = 0;
  for (;;) {
    const std::size_t end = path_list.find(':', begin);
    std::string entry = path_list.substr(begin, end == std::string::npos ? end : end - begin);
    if (entry.empty()) entry = ".";
    const fs::path candidate = fs::path(entry) / gnuplot;
    if (executable(candidate)) return candidate;
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  return {};
}

std::vector<Eigen::Index> ThinForPlot(const Eigen::Ref<const Eigen::VectorXd>& y,
                                      Eigen::Index max_points) {
  ILC_CHECK_ARGUMENT(max_points == 0 || max_points >= 4, "ThinForPlot: max_points = ", max_points,
                     " must be 0 or >= 4");
  const Eigen::Index n = y.size();
  std::vector<Eigen::Index> keep;
  if (max_points == 0 || n <= max_points) {
    keep.resize(static_cast<std::size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i) keep[static_cast<std::size_t>(i)] = i;
    return keep;
  }
  const bool has_gaps = !y.allFinite();
  // Each bucket keeps at most 2 samples (3 when gaps must survive).
  const Eigen::Index buckets = (max_points - 2) / (has_gaps ? 3 : 2);
  const Eigen::Index interior = n - 2;
  keep.reserve(static_cast<std::size_t>(max_points));
  keep.push_back(0);
  for (Eigen::Index b = 0; b < buckets; ++b) {
    const Eigen::Index begin = 1 + b * interior / buckets;
    const Eigen::Index end = 1 + (b + 1) * interior / buckets;
    Eigen::Index lo = -1, hi = -1, gap = -1;
    for (Eigen::Index i = begin; i < end; ++i) {
      if (!std::isfinite(y(i))) {
        if (gap < 0) gap = i;
        continue;
      }
      if (lo < 0 || y(i) < y(lo)) lo = i;
      if (hi < 0 || y(i) > y(hi)) hi = i;
    }
    std::array<Eigen::Index, 3> picked = {lo, hi, gap};
    std::sort(picked.begin(), picked.end());
    Eigen::Index last = -1;
    for (const Eigen::Index i : picked) {
      if (i >= 0 && i != last) keep.push_back(i);
      last = i;
    }
  }
  keep.push_back(n - 1);
  return keep;
}

PlotSummary RenderFigure(const Figure& figure, const fs::path& output, const PlotOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  std::string why;
  ILC_CHECK_ARGUMENT(figure.IsValid(&why), "RenderFigure: ", why);
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "RenderFigure: PlotOptions: ", why);
  const std::string extension = LowerExtension(output);
  ILC_CHECK_ARGUMENT(extension == ".png" || extension == ".svg", "RenderFigure: ", output.string(),
                     ": the extension must be .png or .svg, got '", output.extension().string(),
                     "'");

  PlotSummary summary;
  summary.output = output;
  auto finish = [&](PlotStatus status, std::string message) {
    summary.status = status;
    summary.message = std::move(message);
    summary.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!summary.ok() && !options.quiet) {
      std::cerr << "warning: plot " << output.string() << " not written: " << summary.message
                << "\n";
    }
    return summary;
  };

  const fs::path gnuplot = FindGnuplot(options.gnuplot);
  if (gnuplot.empty()) {
    return finish(PlotStatus::kGnuplotMissing,
                  "'" + options.gnuplot + "' not found" +
                      (options.gnuplot.find('/') == std::string::npos ? " on PATH" : "") +
                      " (install gnuplot to get figures)");
  }

  // The image keeps its requested extension's case in the rendered name,
  // so the kept script writes exactly `output`'s file name.
  const std::string stem = output.stem().string();
  const Rendered rendered = Compose(figure, stem, output.extension().string(), options);
  summary.points_given = rendered.points_given;
  summary.points_plotted = rendered.points_plotted;

  std::string image;
  try {
    const TemporaryDirectory work;
    WriteFileAtomically(work.path() / (stem + ".gp"), rendered.script);
    WriteFileAtomically(work.path() / (stem + ".dat"), rendered.data);
    const RunResult run = RunGnuplot(gnuplot, work.path(), stem + ".gp", options.timeout_seconds);
    if (!run.ok) return finish(PlotStatus::kGnuplotFailed, run.message);
    const fs::path rendered_image = work.path() / output.filename();
    std::error_code ec;
    if (!fs::exists(rendered_image, ec) || fs::file_size(rendered_image, ec) == 0) {
      return finish(PlotStatus::kGnuplotFailed,
                    "gnuplot wrote no image: " + Tail(ReadTextFile(work.path() / "gnuplot.log")));
    }
    image = ReadTextFile(rendered_image);
  } catch (const std::exception& e) {
    return finish(PlotStatus::kGnuplotFailed, e.what());
  }

  try {
    WriteFileAtomically(output, image);
    if (options.keep_script) {
      const fs::path dir = output.parent_path();
      summary.script = dir / (stem + ".gp");
      summary.data = dir / (stem + ".dat");
      WriteFileAtomically(summary.script, rendered.script);
      WriteFileAtomically(summary.data, rendered.data);
    }
  } catch (const std::exception& e) {
    return finish(PlotStatus::kWriteFailed, e.what());
  }
  return finish(PlotStatus::kWritten, "");
}

}  // namespace ilc
