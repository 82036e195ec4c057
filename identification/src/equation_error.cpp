#include "ilc/identification/equation_error.h"

#include <ceres/ceres.h>

#include <Eigen/QR>
#include <chrono>
#include <cmath>
#include <sstream>

#include "ceres_parameters.h"
#include "covariance_internal.h"
#include "ilc/core/errors.h"
#include "ilc/core/filter.h"

namespace ilc::identification {

using ::ilc::internal::Concat;

namespace {

// r = M z (z the scaled parameters), J = M.
class LinearResidual : public ceres::CostFunction {
 public:
  explicit LinearResidual(Eigen::MatrixXd M) : M_(std::move(M)) {
    set_num_residuals(static_cast<int>(M_.rows()));
    mutable_parameter_block_sizes()->push_back(static_cast<int32_t>(M_.cols()));
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Eigen::VectorXd> z(parameters[0], M_.cols());
    Eigen::Map<Eigen::VectorXd>(residuals, M_.rows()) = M_ * z;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          jacobians[0], M_.rows(), M_.cols()) = M_;
    }
    return true;
  }

 private:
  Eigen::MatrixXd M_;
};

struct Signals {
  Eigen::MatrixXd q, qd, qdd;  // n x outputs
  Eigen::VectorXd u;
};

Signals Differentiate(const DriveData& d, const EquationErrorOptions& o, InputHold hold) {
  Signals s;
  Eigen::VectorXd u = d.input;
  if (hold == InputHold::kZeroOrder) {
    // With a held input the central second difference at sample k is the
    // mean acceleration over [k-1, k+1]: pair it with the mean input.
    for (Eigen::Index k = u.size() - 1; k >= 1; --k) u[k] = 0.5 * (d.input[k] + d.input[k - 1]);
  }
  if (o.lowpass_cutoff_hz > 0.0) {
    const SosFilter f = ButterworthLowPass(o.lowpass_order, o.lowpass_cutoff_hz, 1.0 / d.sample_time);
    const FilteredDerivatives fd = FilterAndDifferentiate(f, d.outputs);
    s.q = fd.value;
    s.qd = fd.first;
    s.qdd = fd.second;
    s.u = f.FiltFilt(u);
  } else {
    s.q = d.outputs;
    s.qd = FirstDerivative(d.outputs, d.sample_time);
    s.qdd = SecondDerivative(d.outputs, d.sample_time);
    s.u = u;
  }
  return s;
}

// Rows of Phi theta = 0 for one experiment (P columns).
Eigen::MatrixXd Regressor(const DriveModelOptions& model, const Eigen::VectorXd& p,
                          const Signals& s, Eigen::Index a, Eigen::Index b, bool motor_only) {
  const double vs = model.friction_velocity_scale;
  auto sgn = [&](double v) { return SmoothSign(v, vs, model.friction_law); };
  const Eigen::Index n = b - a;
  if (model.kind == DriveKind::kRigid) {
    using M = RigidDrive;
    Eigen::MatrixXd Phi = Eigen::MatrixXd::Zero(n, M::kParameters);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index k = a + i;
      Phi(i, M::kJ) = s.qdd(k, 0);
      Phi(i, M::kD) = s.qd(k, 0);
      Phi(i, M::kFc) = sgn(s.qd(k, 0));
      Phi(i, M::kTau0) = 1.0;
      Phi(i, M::kGain) = -s.u[k];
    }
    return Phi;
  }
  using M = TwoMassDrive;
  const double N = p[M::kN];
  const double c = model.motor_output_on_load_side ? N : 1.0;  // th_m = c y0
  const Eigen::Index per_sample = motor_only ? 1 : 2;
  Eigen::MatrixXd Phi = Eigen::MatrixXd::Zero(per_sample * n, M::kParameters);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index k = a + i;
    const double thm = c * s.q(k, 0), wm = c * s.qd(k, 0), am = c * s.qdd(k, 0);
    const double thl = s.q(k, 1) - p[M::kEl], wl = s.qd(k, 1), al = s.qdd(k, 1);
    const double delta = thm / N - thl, deltad = wm / N - wl;
    const Eigen::Index r = per_sample * i, l = r + 1;
    Phi(r, M::kJm) = N * am;
    Phi(r, M::kDm) = N * wm;
    Phi(r, M::kFmc) = N * sgn(wm / N);
    Phi(r, M::kTaum) = N;
    Phi(r, M::kKr) = delta;
    Phi(r, M::kDr) = deltad;
    Phi(r, M::kGain) = -N * s.u[k];
    if (motor_only) continue;
    Phi(l, M::kJl) = al;
    Phi(l, M::kDl) = wl;
    Phi(l, M::kFlc) = sgn(wl);
    Phi(l, M::kTaul) = 1.0;
    Phi(l, M::kKr) = -delta;
    Phi(l, M::kDr) = -deltad;
  }
  return Phi;
}

}  // namespace

std::string EquationErrorSummary::BriefReport() const {
  std::ostringstream os;
  os << "equation error: " << ToString(termination) << ", " << rows << " rows, residual RMS "
     << residual_rms << ", " << solve_time_s << " s";
  return os.str();
}

EquationErrorSummary EstimateEquationError(const DriveModelOptions& model,
                                           const ParameterSet& given,
                                           const std::vector<DriveData>& experiments,
                                           const EquationErrorOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "equation-error options: ", why);
  ILC_CHECK_ARGUMENT(model.IsValid(&why), "drive model: ", why);
  ILC_CHECK_ARGUMENT(given.IsValid(&why), why);
  ILC_CHECK_ARGUMENT(model.kind != DriveKind::kTwoStage,
                     "equation error is not available for the two-stage drive (its intermediate "
                     "stage is not measured); use the output-error estimator");
  ILC_CHECK_ARGUMENT(model.kind != DriveKind::kTorsion && model.kind != DriveKind::kTwoMassTorsion,
                     "equation error is not available for the torsion models; use the "
                     "output-error estimator");
  ILC_CHECK_ARGUMENT(model.kind != DriveKind::kTwoMassGear && !model.controller.enabled,
                     "equation error is not available for the two_mass_gear model or a closed-loop "
                     "log; use the output-error estimator");
  const int P = NumParameters(model.kind);
  ILC_CHECK_ARGUMENT(given.size() == P, "the model has ", P, " parameters, the parameter set ",
                     given.size());
  if (model.kind == DriveKind::kTwoMass) {
    ILC_CHECK_ARGUMENT(given.at(TwoMassDrive::kN).fixed,
                       "equation error needs the gear ratio 'N' fixed");
    ILC_CHECK_ARGUMENT(given.at(TwoMassDrive::kEl).fixed,
                       "equation error needs the encoder offset 'e_l' fixed");
  }
  ILC_CHECK_ARGUMENT(!experiments.empty(), "no experiment given");
  ILC_CHECK_ARGUMENT(!options.motor_equation_only || model.kind == DriveKind::kTwoMass,
                     "motor_equation_only applies to the two_mass model");
  const auto t0 = std::chrono::steady_clock::now();
  // The motor equation alone does not see the load's parameters: held.
  ParameterSet parameters = given;
  if (options.motor_equation_only) {
    for (int j : {TwoMassDrive::kJl, TwoMassDrive::kDl, TwoMassDrive::kFlc, TwoMassDrive::kTaul})
      parameters.at(j).fixed = true;
  }

  const Eigen::VectorXd p0 = parameters.InitialValues();
  const Eigen::VectorXd scale = parameters.Scales();
  std::vector<Eigen::MatrixXd> blocks;
  Eigen::Index rows = 0;
  for (const DriveData& d : experiments) {
    ValidateDriveData(d, NumOutputs(model.kind), 2 * options.trim_samples + 10);
    const Signals s = Differentiate(d, options, InputHold::kZeroOrder);
    blocks.push_back(Regressor(model, p0, s, options.trim_samples,
                               d.samples() - options.trim_samples, options.motor_equation_only));
    rows += blocks.back().rows();
  }
  Eigen::MatrixXd Phi(rows, P);
  Eigen::Index r0 = 0;
  for (const auto& b : blocks) {
    Phi.middleRows(r0, b.rows()) = b;
    r0 += b.rows();
  }

  // Ordinary least squares on the free columns gives the equation-error
  // noise level that whitens the rows for the final (bounded, prior) solve.
  const std::vector<int> free = parameters.FreeIndices();
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(rows);
  for (int j = 0; j < P; ++j) {
    if (parameters.at(j).fixed) rhs -= Phi.col(j) * p0[j];
  }
  ILC_CHECK_ARGUMENT(rhs.squaredNorm() > 0.0,
                     "the equation-error problem is homogeneous: fix the gain (or one inertia) "
                     "at a non-zero value to set the scale");
  Eigen::MatrixXd A(rows, static_cast<Eigen::Index>(free.size()));
  for (std::size_t i = 0; i < free.size(); ++i) A.col(static_cast<Eigen::Index>(i)) = Phi.col(free[i]);
  const Eigen::VectorXd theta = A.colPivHouseholderQr().solve(rhs);
  const double dof = std::max<double>(1.0, static_cast<double>(rows) - static_cast<double>(free.size()));
  double sigma_e = std::sqrt((A * theta - rhs).squaredNorm() / dof);
  if (!(sigma_e > 0.0)) sigma_e = 1e-300 + 1e-12 * rhs.norm() / std::sqrt(static_cast<double>(rows));

  // Start from the OLS solution clamped into the bounds.
  Eigen::VectorXd z = p0.cwiseQuotient(scale);
  for (std::size_t i = 0; i < free.size(); ++i) {
    const ParameterSpec& s = parameters.at(free[i]);
    z[free[i]] = std::clamp(theta[static_cast<Eigen::Index>(i)], s.lower, s.upper) / scale[free[i]];
  }
  ceres::Problem problem;
  internal::AddParameterBlock(parameters, scale, z.data(), &problem);
  problem.AddResidualBlock(new LinearResidual((Phi * scale.asDiagonal()) / sigma_e), nullptr,
                           z.data());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.logging_type = ceres::SILENT;
  so.max_num_iterations = 100;
  so.function_tolerance = 1e-14;
  so.parameter_tolerance = 1e-14;
  ceres::Solver::Summary cs;
  ceres::Solve(so, &problem, &cs);

  EquationErrorSummary summary;
  summary.termination = cs.termination_type == ceres::CONVERGENCE ? Termination::kConverged
                        : cs.termination_type == ceres::NO_CONVERGENCE ? Termination::kNoConvergence
                                                                       : Termination::kFailure;
  summary.message = cs.message;
  summary.iterations = static_cast<int>(cs.iterations.size()) - 1;
  summary.rows = static_cast<int>(rows);
  const Eigen::VectorXd p = z.cwiseProduct(scale);
  summary.residual_rms = (Phi * p).norm() / std::sqrt(static_cast<double>(rows));

  EstimatedParameters& res = summary.result;
  res.estimates = p;
  if (options.compute_covariance && !free.empty()) {
    Eigen::MatrixXd cz;
    if (internal::GaussNewtonCovariance(&problem, z.data(), P, ceres::DENSE_SVD, 1, &cz)) {
      // Rows were whitened by the OLS sigma_e; rescale to the final residual.
      const double f = std::pow(summary.residual_rms * std::sqrt(static_cast<double>(rows) / dof) / sigma_e, 2);
      res.covariance = f * (scale.asDiagonal() * cz * scale.asDiagonal());
      res.covariance_ok = res.covariance.allFinite();
    }
  }
  internal::FinishEstimates(parameters, options.compute_covariance, &res);
  summary.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

}  // namespace ilc::identification
