#pragma once
// Elastic transmissions: the two-stage drive of the plant (paper eqs. 1-3)
// and the equivalent single-stage drive used for control (eqs. 4-6).

#include "ilc/core/mechanics.h"
#include "ilc/robot/parameters.h"

namespace ilc::robot {

/// Equivalent single-stage drive of paper eq. (4); see ilc/core/mechanics.h.
using EquivalentDrive = ::ilc::EquivalentDrive;

/// Eq. (4); d_req = 0 if either damper is 0. @throws std::invalid_argument
/// for non-positive stiffness or gear ratio, or negative damping.
EquivalentDrive MakeEquivalentDrive(const DriveParameters& drive);

/// Load-side natural frequency (Hz) with the motor locked, for a load
/// inertia j_l (load units), of
///  - the two-stage drive: lowest root of the 2-DOF chain
///    [J_i N2^2, 0; 0, J_l] x'' + K x = 0 with the intermediate expressed in
///    load units (x_i = th_i / N2), K = [k_r1 N2^2 + k_r2, -k_r2; -k_r2, k_r2];
///  - the equivalent drive: sqrt(k_req / J_l) / (2 pi).
/// @throws std::invalid_argument unless j_l > 0.
double TwoStageLockedMotorModeHz(const DriveParameters& drive, double j_l);
double EquivalentLockedMotorModeHz(const DriveParameters& drive, double j_l);

/// Highest natural frequency of the two-stage drive chain (motor, inertia
/// J_m; intermediate, J_i; load, j_l), Hz: what limits the explicit
/// integration step (see SimulationOptions::substeps).
double TwoStageFastestModeHz(const DriveParameters& drive, double j_l);

}  // namespace ilc::robot
