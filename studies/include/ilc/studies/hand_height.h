#pragma once
// The hand heights a robot parameter file allows, checked once for every
// workflow that runs the task or an excitation at a height (`ilc simulate`,
// `ilc reproduce-paper`, `ilc compare`).

#include <string>

#include "ilc/robot/parameters.h"

namespace ilc::studies {

/// The range of the hand height z_h, m: [base_height, base_height +
/// 2 lift_max] of the parameters' geometry (docs/robot.md, Geometry;
/// [1.6, 6.1] m for data/robots/lcd_robot.yaml).
struct HandHeightRange {
  double low_m = 0.0;
  double high_m = 0.0;
};

HandHeightRange HandHeights(const robot::RobotParameters& parameters);

/// @throws std::invalid_argument "<what> <height> m is outside [<low>,
///   <high>] m, the hand height range of <parameter_file>" unless
///   low - 1e-12 <= height_m <= high + 1e-12 (also for a NaN height).
///   `what` names the user's option, e.g. "--height" or "--heights:".
void CheckHandHeight(const robot::RobotParameters& parameters, double height_m,
                     const std::string& what, const std::string& parameter_file);

}  // namespace ilc::studies
