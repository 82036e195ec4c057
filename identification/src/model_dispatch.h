#pragma once
// Runtime DriveModelOptions -> compile-time model type (private).

#include <stdexcept>

#include "ilc/identification/drive_models.h"

namespace ilc::identification::internal {

/// Calls f(model) with the model struct that `options` describes.
template <typename F>
decltype(auto) VisitDriveModel(const DriveModelOptions& options, F&& f) {
  switch (options.kind) {
    case DriveKind::kRigid: {
      RigidDrive m;
      m.velocity_scale = options.friction_velocity_scale;
      m.friction_law = options.friction_law;
      return f(m);
    }
    case DriveKind::kTwoMass: {
      TwoMassDrive m;
      m.velocity_scale = options.friction_velocity_scale;
      m.friction_law = options.friction_law;
      m.motor_output_on_load_side = options.motor_output_on_load_side;
      return f(m);
    }
    case DriveKind::kTwoStage: {
      TwoStageDrive m;
      m.velocity_scale = options.friction_velocity_scale;
      m.friction_law = options.friction_law;
      m.motor_output_on_load_side = options.motor_output_on_load_side;
      return f(m);
    }
    case DriveKind::kTwoMassTorsion: {
      TwoMassTorsionDrive m;
      m.velocity_scale = options.friction_velocity_scale;
      m.friction_law = options.friction_law;
      m.motor_output_on_load_side = options.motor_output_on_load_side;
      return f(m);
    }
    case DriveKind::kTorsion: {
      TorsionalLinkMode m;
      return f(m);
    }
  }
  throw std::invalid_argument("unknown drive model kind");
}

}  // namespace ilc::identification::internal
