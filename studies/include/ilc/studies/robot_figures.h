#pragma once
// Figures of a closed-loop run of the robot.

#include <filesystem>

#include "ilc/plot/plot.h"
#include "ilc/robot/simulator.h"

namespace ilc::studies {

/// The paper's fig. 4: panel 1, phi_e and ph3 + ph4 against time (mrad);
/// panel 2, phi_e against ph3 + ph4 (scatter, mrad) with the line
/// phi_e = ph3 + ph4 for reference.
/// @throws std::invalid_argument if the result's arrays differ in length.
Figure Figure4(const robot::SimulationResult& result);

/// Renders Figure4(result) to `output` (.png or .svg) with RenderFigure:
/// never throws for a missing gnuplot; see plot.h.
PlotSummary WriteFigure4(const robot::SimulationResult& result, const std::filesystem::path& output,
                         const PlotOptions& options = {});

}  // namespace ilc::studies
