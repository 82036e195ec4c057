#include "ilc/identification/drive_models.h"

#include <limits>

#include "ilc/core/errors.h"
#include "model_dispatch.h"

namespace ilc::identification {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Units {
  std::string pos, torque, inertia, viscous, stiffness, damping, ratio;
};

Units LoadUnits(LoadMotion motion) {
  if (motion == LoadMotion::kLinear) {
    return {"m", "N", "kg", "N s/m", "N/m", "N s/m", "rad/m"};
  }
  return {"rad", "N m", "kg m^2", "N m s/rad", "N m/rad", "N m s/rad", "1"};
}

const Units kMotor{"rad", "N m", "kg m^2", "N m s/rad", "N m/rad", "N m s/rad", "1"};

ParameterSpec Positive(std::string name, std::string unit, std::string description,
                       double initial = 1.0) {
  ParameterSpec s;
  s.name = std::move(name);
  s.unit = std::move(unit);
  s.description = std::move(description);
  s.initial = initial;
  s.lower = 0.0;
  return s;
}

ParameterSpec Free(std::string name, std::string unit, std::string description) {
  ParameterSpec s;
  s.name = std::move(name);
  s.unit = std::move(unit);
  s.description = std::move(description);
  return s;
}

ParameterSpec Fixed(std::string name, std::string unit, std::string description, double value) {
  ParameterSpec s = Positive(std::move(name), std::move(unit), std::move(description), value);
  s.fixed = true;
  s.lower = -kInf;
  return s;
}

}  // namespace

bool DriveModelOptions::IsValid(std::string* why) const {
  if (!(friction_velocity_scale > 0.0) || !std::isfinite(friction_velocity_scale)) {
    if (why != nullptr) {
      *why = ::ilc::internal::Concat("friction_velocity_scale must be finite and > 0, got ",
                              friction_velocity_scale);
    }
    return false;
  }
  if (motor_output_on_load_side && (kind == DriveKind::kRigid || kind == DriveKind::kTorsion)) {
    if (why != nullptr) *why = "motor_output_on_load_side needs an elastic drive model";
    return false;
  }
  if (!(band_smoothing > 0.0) || !(rate_smoothing > 0.0)) {
    if (why != nullptr) *why = "band_smoothing and rate_smoothing must be > 0";
    return false;
  }
  if (controller.enabled && kind != DriveKind::kRigid && kind != DriveKind::kTwoMass) {
    if (why != nullptr) *why = "a closed-loop controller is available for the rigid and two_mass models";
    return false;
  }
  if (gear_output_friction && kind != DriveKind::kTwoMassGear) {
    if (why != nullptr) *why = "gear_output_friction applies to the two_mass_gear model";
    return false;
  }
  if ((kind == DriveKind::kTorsion || kind == DriveKind::kTwoMassTorsion) &&
      load_motion == LoadMotion::kLinear) {
    if (why != nullptr) *why = "the torsion model is rotary: load_motion must be rotary";
    return false;
  }
  return true;
}

namespace {
DriveModelOptions OptionsOf(DriveKind kind) {
  DriveModelOptions o;
  o.kind = kind;
  return o;
}
}  // namespace

int NumStates(DriveKind kind) {
  return internal::VisitDriveModel(OptionsOf(kind), [](const auto& m) {
    return std::remove_cvref_t<decltype(m)>::kStates;
  });
}

int NumOutputs(DriveKind kind) {
  return internal::VisitDriveModel(OptionsOf(kind), [](const auto& m) {
    return std::remove_cvref_t<decltype(m)>::kOutputs;
  });
}

int NumParameters(DriveKind kind) {
  return internal::VisitDriveModel(OptionsOf(kind), [](const auto& m) {
    return std::remove_cvref_t<decltype(m)>::kParameters;
  });
}

std::vector<std::string> OutputNames(DriveKind kind) {
  if (kind == DriveKind::kRigid) return {"position"};
  if (kind == DriveKind::kTorsion) return {"hand_yaw"};
  if (kind == DriveKind::kTwoMassTorsion) return {"motor_position", "load_position", "hand_yaw"};
  if (kind == DriveKind::kTwoMassGear) return {"motor_position", "load_position"};
  return {"motor_position", "load_position"};
}

ParameterSet DefaultParameters(const DriveModelOptions& options) {
  const Units l = LoadUnits(options.load_motion);
  const Units& m = kMotor;
  ParameterSet set;
  switch (options.kind) {
    case DriveKind::kRigid:
      set.Add(Positive("J", l.inertia, "inertia (mass)"));
      set.Add(Positive("d", l.viscous, "viscous friction", 0.0));
      set.Add(Positive("f_c", l.torque, "Coulomb friction", 0.0));
      set.Add(Free("tau_0", l.torque, "constant opposing torque (force), e.g. gravity"));
      set.Add(Fixed("gain", l.torque, "drive torque (force) per unit of measured input", 1.0));
      break;
    case DriveKind::kTwoMass:
    case DriveKind::kTwoMassTorsion:
    case DriveKind::kTwoMassGear:
      set.Add(Positive("J_m", m.inertia, "motor inertia"));
      set.Add(Positive("d_m", m.viscous, "motor viscous friction", 0.0));
      set.Add(Positive("f_mc", m.torque, "motor Coulomb friction", 0.0));
      set.Add(Free("tau_m", m.torque, "constant motor-side disturbance torque"));
      set.Add(Positive("J_l", l.inertia, "load inertia (mass)"));
      set.Add(Positive("d_l", l.viscous, "load viscous friction", 0.0));
      set.Add(Positive("f_lc", l.torque, "load Coulomb friction", 0.0));
      set.Add(Free("tau_l", l.torque, "constant load torque (force), e.g. gravity"));
      set.Add(Positive("k_r", l.stiffness, "transmission stiffness, load side"));
      set.Add(Positive("d_r", l.damping, "transmission damping, load side", 0.0));
      set.Add(Fixed("N", l.ratio, "gear ratio (motor angle per load position)", 1.0));
      set.Add(Fixed("gain", m.torque, "motor torque per unit of measured input", 1.0));
      set.Add(Fixed("e_l", l.pos, "load encoder offset against the motor encoder", 0.0));
      if (options.kind == DriveKind::kTwoMassTorsion) {
        set.Add(Positive("I", "kg m^2", "yaw inertia of the upper assembly about the twist axes"));
        set.Add(Positive("k_t", "N m/rad", "series torsional stiffness of Joints 3 and 4"));
        set.Add(Positive("d_t", "N m s/rad", "series torsional damping of Joints 3 and 4", 0.0));
        set.Add(Fixed("psi_0", "rad", "offset of the measured hand yaw", 0.0));
      }
      if (options.kind == DriveKind::kTwoMassGear) {
        const bool cubic = options.gear_stiffness == GearStiffness::kCubic;
        const bool band = options.gear_stiffness == GearStiffness::kBacklash;
        const bool dahl = options.gear_hysteresis == GearHysteresis::kDahl;
        const std::string cube = options.load_motion == LoadMotion::kLinear ? "N/m^3" : "N m/rad^3";
        ParameterSpec k3 = Free("k_3", cube, "cubic stiffness of the gear curve");
        k3.fixed = !cubic;
        k3.scale = 1.0;
        set.Add(k3);
        ParameterSpec b = Positive("b", l.pos, "half-width of the backlash band", 0.0);
        b.fixed = !band;
        set.Add(b);
        ParameterSpec kb = Positive("k_b", l.stiffness, "stiffness inside the backlash band", 0.0);
        kb.fixed = !band;
        set.Add(kb);
        ParameterSpec kh = Positive("k_h", l.stiffness, "initial stiffness of the Dahl hysteresis", 0.0);
        kh.fixed = !dahl;
        set.Add(kh);
        ParameterSpec fh = Positive("f_h", l.torque, "saturation torque of the Dahl hysteresis", 1.0);
        fh.fixed = !dahl;
        fh.lower = 1e-12;
        set.Add(fh);
      }
      break;
    case DriveKind::kTwoStage:
      set.Add(Positive("J_m", m.inertia, "motor inertia"));
      set.Add(Positive("d_m", m.viscous, "motor viscous friction", 0.0));
      set.Add(Positive("f_mc", m.torque, "motor Coulomb friction", 0.0));
      set.Add(Free("tau_m", m.torque, "constant motor-side disturbance torque"));
      set.Add(Fixed("N1", "1", "first-stage gear ratio", 1.0));
      set.Add(Positive("k_r1", m.stiffness, "first-stage stiffness"));
      set.Add(Positive("d_r1", m.damping, "first-stage damping", 0.0));
      set.Add(Positive("J_i", m.inertia, "intermediate inertia"));
      set.Add(Positive("d_i", m.viscous, "intermediate viscous friction", 0.0));
      set.Add(Positive("f_ic", m.torque, "intermediate Coulomb friction", 0.0));
      set.Add(Fixed("N2", l.ratio, "second-stage gear ratio", 1.0));
      set.Add(Positive("k_r2", l.stiffness, "second-stage stiffness, load side"));
      set.Add(Positive("d_r2", l.damping, "second-stage damping, load side", 0.0));
      set.Add(Positive("J_l", l.inertia, "load inertia (mass)"));
      set.Add(Positive("d_l", l.viscous, "load viscous friction", 0.0));
      set.Add(Positive("f_lc", l.torque, "load Coulomb friction", 0.0));
      set.Add(Free("tau_l", l.torque, "constant load torque (force), e.g. gravity"));
      set.Add(Fixed("gain", m.torque, "motor torque per unit of measured input", 1.0));
      set.Add(Fixed("e_l", l.pos, "load encoder offset against the motor encoder", 0.0));
      break;
    case DriveKind::kTorsion: {
      ParameterSpec inertia =
          Positive("I", "kg m^2", "yaw inertia of the upper assembly about the twist axes");
      inertia.fixed = true;
      set.Add(inertia);
      set.Add(Positive("k_t", "N m/rad", "series torsional stiffness of Joints 3 and 4"));
      set.Add(Positive("d_t", "N m s/rad", "series torsional damping of Joints 3 and 4", 0.0));
      set.Add(Fixed("psi_0", "rad", "offset of the measured hand yaw", 0.0));
      break;
    }
  }
  return set;
}

Eigen::VectorXd EquivalentTwoMass(const Eigen::Ref<const Eigen::VectorXd>& s) {
  using S = TwoStageDrive;
  using M = TwoMassDrive;
  ILC_CHECK_ARGUMENT(s.size() == S::kParameters, "EquivalentTwoMass: expected ",
                     S::kParameters, " two-stage parameters, got ", s.size());
  Eigen::VectorXd m(M::kParameters);
  const double N1 = s[S::kN1], N2 = s[S::kN2];
  m[M::kJm] = s[S::kJm] + s[S::kJi] / (N1 * N1);
  m[M::kDm] = s[S::kDm] + s[S::kDi] / (N1 * N1);
  m[M::kFmc] = s[S::kFmc] + s[S::kFic] / N1;
  m[M::kTaum] = s[S::kTaum];
  m[M::kJl] = s[S::kJl];
  m[M::kDl] = s[S::kDl];
  m[M::kFlc] = s[S::kFlc];
  m[M::kTaul] = s[S::kTaul];
  m[M::kKr] = 1.0 / (1.0 / (s[S::kKr1] * N2 * N2) + 1.0 / s[S::kKr2]);
  m[M::kDr] = 1.0 / (1.0 / (s[S::kDr1] * N2 * N2) + 1.0 / s[S::kDr2]);
  m[M::kN] = N1 * N2;
  m[M::kGain] = s[S::kGain];
  m[M::kEl] = s[S::kEl];
  return m;
}

Eigen::MatrixXd SimulateDrive(const DriveModelOptions& model,
                              const Eigen::Ref<const Eigen::VectorXd>& parameters,
                              const Eigen::Ref<const Eigen::VectorXd>& x0,
                              const Eigen::Ref<const Eigen::VectorXd>& input, double Ts,
                              int substeps, InputHold hold, Eigen::MatrixXd* states) {
  std::string why;
  ILC_CHECK_ARGUMENT(model.IsValid(&why), "SimulateDrive: ", why);
  ILC_CHECK_ARGUMENT(Ts > 0.0, "SimulateDrive: sample time must be > 0, got ", Ts);
  ILC_CHECK_ARGUMENT(substeps >= 1, "SimulateDrive: substeps must be >= 1, got ", substeps);
  return internal::VisitDriveModel(model, [&](const auto& m) {
    using Model = std::remove_cvref_t<decltype(m)>;
    ILC_CHECK_ARGUMENT(parameters.size() == Model::kParameters, "SimulateDrive: expected ",
                       Model::kParameters, " parameters, got ", parameters.size());
    ILC_CHECK_ARGUMENT(x0.size() == Model::kStates, "SimulateDrive: expected ", Model::kStates,
                       " initial states, got ", x0.size());
    const Eigen::Index n = input.size();
    Eigen::MatrixXd y(n, Model::kOutputs);
    if (states != nullptr) states->resize(n, Model::kStates);
    Eigen::Matrix<double, Model::kStates, 1> x = x0;
    Eigen::Matrix<double, Model::kOutputs, 1> yk;
    const Eigen::VectorXd p = parameters;
    for (Eigen::Index k = 0; k < n; ++k) {
      m.Output(p.data(), x.data(), yk.data());
      y.row(k) = yk.transpose();
      if (states != nullptr) states->row(k) = x.transpose();
      if (k + 1 < n) IntegrateSample(m, p.data(), input[k], input[k + 1], Ts, substeps, hold, &x);
    }
    return y;
  });
}

}  // namespace ilc::identification
