#include "ilc/studies/robot_figures.h"

#include "ilc/core/errors.h"

namespace ilc::studies {

Figure Figure4(const robot::SimulationResult& r) {
  ILC_CHECK_ARGUMENT(r.phi_e.size() == r.time.size() && r.q.rows() == r.time.size(),
                     "Figure4: ", r.time.size(), " samples of time, ", r.phi_e.size(),
                     " of phi_e and ", r.q.rows(), " of q");
  const Eigen::VectorXd phi_mrad = r.phi_e * 1e3;
  const Eigen::VectorXd twist_mrad = (r.q.col(robot::kPh3) + r.q.col(robot::kPh4)) * 1e3;
  Figure figure;
  figure.title = "Angle error phi_e and link twist ph3 + ph4 (fig. 4)";
  figure.columns = 2;
  figure.width_px = 1400;
  figure.height_px = 600;
  PlotPanel& time =
      figure.AddPanel("against time", PlotAxis::Make("time", "s"), PlotAxis::Make("angle", "mrad"));
  time.AddLine("phi_e", r.time, phi_mrad);
  time.AddLine("ph3 + ph4", r.time, twist_mrad);
  PlotPanel& scatter =
      figure.AddPanel("phi_e against ph3 + ph4", PlotAxis::Make("ph3 + ph4", "mrad"),
                      PlotAxis::Make("phi_e", "mrad"));
  scatter.legend = "top left";
  scatter.AddScatter("samples", twist_mrad, phi_mrad).point_size = 0.3;
  Eigen::VectorXd line(2);
  line << twist_mrad.minCoeff(), twist_mrad.maxCoeff();
  scatter.AddLine("phi_e = ph3 + ph4", line, line);
  return figure;
}

PlotSummary WriteFigure4(const robot::SimulationResult& result, const std::filesystem::path& output,
                         const PlotOptions& options) {
  return RenderFigure(Figure4(result), output, options);
}

}  // namespace ilc::studies
