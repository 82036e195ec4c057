// Fig. 4 of a closed-loop run: the panels hold the run's own samples, and
// the rendered files are PNG and SVG.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "ilc/robot/parameters_io.h"
#include "ilc/robot/simulator.h"
#include "ilc/studies/robot_figures.h"

namespace ilc::studies {
namespace {

namespace fs = std::filesystem;
using robot::kPh3;
using robot::kPh4;

const robot::SimulationResult& ShortRun() {
  static const robot::SimulationResult result = [] {
    const robot::RobotParameters p = robot::ReadRobotParameters(
        ConfigNode::LoadFile(ILC_SOURCE_DIR "/data/robots/lcd_robot.yaml"));
    const robot::RobotModel model(p, true);
    robot::TaskOptions task;
    task.height_m = 1.6;
    task.still_s = 0.2;
    task.move_s = 0.8;
    task.dwell_s = 0.3;
    return robot::Simulate(p, robot::BuildTaskReference(model, task), robot::SimulationOptions{});
  }();
  return result;
}

TEST(RobotFigures, FigureFourPanelsAndImage) {
  const robot::SimulationResult& r = ShortRun();
  const Figure figure = Figure4(r);
  std::string why;
  ASSERT_TRUE(figure.IsValid(&why)) << why;
  ASSERT_EQ(figure.panels.size(), 2u);
  ASSERT_EQ(figure.panels[0].series.size(), 2u);
  EXPECT_EQ(figure.panels[0].series[0].y, Eigen::VectorXd(r.phi_e * 1e3));
  EXPECT_EQ(figure.panels[0].series[1].y, Eigen::VectorXd((r.q.col(kPh3) + r.q.col(kPh4)) * 1e3));
  EXPECT_EQ(figure.panels[1].series[0].x, figure.panels[0].series[1].y);
  EXPECT_EQ(figure.panels[1].series[0].y, figure.panels[0].series[0].y);
  if (FindGnuplot().empty()) GTEST_SKIP() << "gnuplot not on PATH";
  const fs::path dir = fs::temp_directory_path() / "ilc_robot_figure4_test";
  fs::remove_all(dir);
  PlotOptions options;
  options.quiet = true;
  const PlotSummary png = WriteFigure4(r, dir / "figure4.png", options);
  ASSERT_TRUE(png.ok()) << png.message;
  std::ifstream in(dir / "figure4.png", std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  const PlotSummary svg = WriteFigure4(r, dir / "figure4.svg", options);
  ASSERT_TRUE(svg.ok()) << svg.message;
  EXPECT_GT(fs::file_size(dir / "figure4.svg"), 1000u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ilc::studies
