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
/// Every value must be finite and of a sane magnitude in SI: masses,
/// inertias, stiffnesses and the stage damping dr1, dr2 in
/// [1e-12, 1e12]; damping, friction and the payload 0 or in [1e-12, 1e12];
/// gear ratios n1, n2 and the Coulomb velocity scale in [1e-6, 1e6];
/// lengths that must be > 0 (arm_link_length_m, lift_max_m, l0_m) in
/// [1e-6, 1e3] m, the other lengths and offsets in [-1e3, 1e3] m; gravity
/// in [0, 1e3] m/s^2.
/// @throws ilc::InputError naming the file, line and field for missing,
///         unknown, non-numeric or out-of-range values with the expected
///         range (e.g. "lcd_robot.yaml:93: field 'drives.joint1.jm_kgm2':
///         must be in [1e-12, 1e+12] kg m^2, got 1e-300").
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
