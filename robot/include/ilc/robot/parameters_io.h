#pragma once
// Reading the robot parameter file (data/robots/lcd_robot.yaml is the
// shipped, documented example). The plant sections are geometry, inertia,
// torsion, friction and drives (joint1 .. joint6); the key names and units
// are documented in the shipped file. Every map is checked with
// RequireOnlyKeys, so a misspelt key is an error.

#include <filesystem>

#include "ilc/io/config.h"
#include "ilc/robot/parameters.h"

namespace ilc::robot {

/// Reads the plant sections of a parameter document (other top-level keys
/// are left to the caller).
/// @throws ilc::InputError naming the file, line and field for missing,
///         unknown, non-numeric or out-of-range values (e.g. "field
///         'drives.joint2.kr2': must be > 0, got -1").
RobotParameters ReadRobotParameters(const ConfigNode& root);

/// A whole robot parameter file: only the plant sections are allowed at its
/// top level. @throws ilc::InputError as ReadRobotParameters, or naming the
/// file when it cannot be read.
RobotParameters LoadRobotParameters(const std::filesystem::path& path);

/// The shipped parameter file (data/robots/lcd_robot.yaml): the installed
/// copy under <prefix>/share/ilc/robots/ when `ilc_binary` (the running
/// executable's path, "" to skip) is an installed <prefix>/bin/ilc, else the
/// one in the source tree this library was built from (also when neither
/// exists, so that the error names it).
std::filesystem::path ShippedRobotParametersFile(const std::filesystem::path& ilc_binary = {});

}  // namespace ilc::robot
