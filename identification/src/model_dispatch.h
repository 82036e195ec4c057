#pragma once
// Runtime DriveModelOptions -> compile-time model type (private).

#include <stdexcept>
#include <type_traits>

#include "ilc/identification/drive_models.h"

namespace ilc::identification::internal {

/// A drive model struct with the structural choices of `options`
/// (friction scale and law, motor output side) where the model has them.
template <typename Model>
Model ConfiguredModel(const DriveModelOptions& options) {
  Model m;
  if constexpr (std::is_base_of_v<SmoothFriction, Model>) {
    m.velocity_scale = options.friction_velocity_scale;
    m.friction_law = options.friction_law;
  }
  if constexpr (requires { m.motor_output_on_load_side; }) {
    m.motor_output_on_load_side = options.motor_output_on_load_side;
  }
  if constexpr (std::is_base_of_v<GearShape, Model>) {
    m.band_smoothing = options.band_smoothing;
    m.rate_smoothing = options.rate_smoothing;
  }
  if constexpr (requires { m.gains; }) m.gains = options.controller;
  if constexpr (requires { m.gear_output_friction; }) {
    m.gear_output_friction = options.gear_output_friction;
  }
  return m;
}

/// Calls f(model) with the model struct that `options` describes.
template <typename F>
decltype(auto) VisitDriveModel(const DriveModelOptions& options, F&& f) {
  switch (options.kind) {
    case DriveKind::kRigid:
      return f(ConfiguredModel<RigidDrive>(options));
    case DriveKind::kTwoMass:
      return f(ConfiguredModel<TwoMassDrive>(options));
    case DriveKind::kTwoStage:
      return f(ConfiguredModel<TwoStageDrive>(options));
    case DriveKind::kTwoMassTorsion:
      return f(ConfiguredModel<TwoMassTorsionDrive>(options));
    case DriveKind::kTorsion:
      return f(ConfiguredModel<TorsionalLinkMode>(options));
    case DriveKind::kTwoMassGear:
      return f(ConfiguredModel<TwoMassGearDrive>(options));
  }
  throw std::invalid_argument("unknown drive model kind");
}

}  // namespace ilc::identification::internal
