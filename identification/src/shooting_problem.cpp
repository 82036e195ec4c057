#include "shooting_problem_internal.h"

#include <glog/logging.h>

namespace ilc::identification::internal {

using ::ilc::internal::Concat;

// Velocity by a local linear (= centred quadratic) fit over +-5 samples.
Eigen::MatrixXd SmoothedDerivative(const Eigen::Ref<const Eigen::MatrixXd>& y, double Ts) {
  const Eigen::Index n = y.rows();
  const Eigen::Index m = std::min<Eigen::Index>(5, (n - 1) / 2);
  Eigen::MatrixXd d(n, y.cols());
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Index a = std::max<Eigen::Index>(0, k - m), b = std::min<Eigen::Index>(n - 1, k + m);
    const double tm = 0.5 * static_cast<double>(a + b);
    double stt = 0.0;
    for (Eigen::Index i = a; i <= b; ++i) stt += (i - tm) * (i - tm);
    for (Eigen::Index c = 0; c < y.cols(); ++c) {
      double sty = 0.0;
      for (Eigen::Index i = a; i <= b; ++i) sty += (i - tm) * y(i, c);
      d(k, c) = stt > 0.0 ? sty / (stt * Ts) : 0.0;
    }
  }
  return d;
}
ceres::Solver::Options SolverOptions(const OutputErrorOptions& o) {
  // Ceres reports a rejected trial step with a non-finite residual (a
  // simulation that diverged at a trial point; the trust region then
  // shrinks) as a glog warning of every residual, megabytes on stderr. The
  // outcome is in the summary: below errors, glog stays quiet unless the
  // program set glog up itself.
  if (!google::IsGoogleLoggingInitialized() && FLAGS_minloglevel < google::GLOG_ERROR) {
    FLAGS_minloglevel = google::GLOG_ERROR;
  }
  ceres::Solver::Options s;
  s.minimizer_type = ceres::TRUST_REGION;
  s.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
    s.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    s.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  } else if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
    s.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    s.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  } else {
    s.linear_solver_type = ceres::DENSE_QR;
  }
  s.max_num_iterations = o.max_iterations;
  s.function_tolerance = o.function_tolerance;
  s.parameter_tolerance = o.parameter_tolerance;
  s.gradient_tolerance = o.gradient_tolerance;
  s.num_threads = o.num_threads;
  s.logging_type = ceres::SILENT;
  s.minimizer_progress_to_stdout = false;
  return s;
}

Termination FromCeres(ceres::TerminationType t) {
  switch (t) {
    case ceres::CONVERGENCE:
      return Termination::kConverged;
    case ceres::NO_CONVERGENCE:
      return Termination::kNoConvergence;
    default:
      return Termination::kFailure;
  }
}

std::vector<ChannelFit> FitWithDeflection(const Eigen::Ref<const Eigen::MatrixXd>& measured,
                                          const Eigen::MatrixXd& model_out,
                                          const std::vector<std::string>& names, double f) {
  const Eigen::Index fitted = std::min(model_out.cols(), measured.cols());
  std::vector<ChannelFit> fit = ComputeFit(measured.leftCols(fitted), model_out.leftCols(fitted), names);
  if (f != 0.0 && measured.cols() >= 2) {
    // A motor equation alone predicts the motor side only: its deflection
    // is against the measured load position.
    const Eigen::VectorXd dm = measured.col(0) * f - measured.col(1);
    const Eigen::VectorXd ds =
        model_out.cols() >= 2 ? Eigen::VectorXd(model_out.col(0) * f - model_out.col(1))
                              : Eigen::VectorXd(model_out.col(0) * f - measured.col(1));
    ChannelFit d = ComputeFit(dm, ds, {"deflection"}).front();
    fit.push_back(d);
  }
  return fit;
}

// Names of the outputs the estimator fits (the motor position alone for
// motor_equation_only).
std::vector<std::string> FittedOutputNames(const DriveModelOptions& model,
                                           const OutputErrorOptions& options) {
  std::vector<std::string> names = OutputNames(model.kind);
  if (options.motor_equation_only) names.resize(1);
  return names;
}

void CheckInputs(const DriveModelOptions& model, const ParameterSet& parameters,
                 const std::vector<DriveData>& experiments, const OutputErrorOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "output-error options: ", why);
  ILC_CHECK_ARGUMENT(model.IsValid(&why), "drive model: ", why);
  ILC_CHECK_ARGUMENT(parameters.IsValid(&why), why);
  ILC_CHECK_ARGUMENT(parameters.size() == NumParameters(model.kind), "the model has ",
                     NumParameters(model.kind), " parameters, the parameter set ",
                     parameters.size());
  ILC_CHECK_ARGUMENT(!experiments.empty(), "no experiment given");
  ILC_CHECK_ARGUMENT(!options.motor_equation_only || model.kind == DriveKind::kTwoMass ||
                         model.kind == DriveKind::kTwoMassGear,
                     "motor_equation_only applies to the two_mass and two_mass_gear models");
  ILC_CHECK_ARGUMENT(!model.gear_output_friction || options.motor_equation_only,
                     "gear_output_friction applies with motor_equation_only (the full "
                     "two_mass_gear model has the load's friction in its load equation)");
  ILC_CHECK_ARGUMENT(!options.motor_equation_only || !model.controller.enabled,
                     "motor_equation_only and a closed-loop controller exclude each other");
  const auto fitted = static_cast<int>(FittedOutputNames(model, options).size());
  const auto noise_entries = static_cast<int>(options.output_noise_std.size());
  ILC_CHECK_ARGUMENT(noise_entries == 0 || noise_entries == NumOutputs(model.kind) ||
                         noise_entries == fitted,
                     "output_noise_std has ", noise_entries, " entries, the model has ", fitted,
                     " fitted outputs");
  const int min_samples = std::max(2 * options.shooting_interval, 10);
  for (const DriveData& d : experiments) {
    ValidateDriveData(d, NumOutputs(model.kind), min_samples);
    ILC_CHECK_ARGUMENT(std::abs(d.sample_time - experiments.front().sample_time) <=
                           1e-9 * experiments.front().sample_time,
                       "data '", d.name, "': sample time ", d.sample_time, " s differs from ",
                       experiments.front().sample_time, " s of the first experiment");
  }
}

std::vector<double> NoiseLevels(const std::vector<DriveData>& experiments,
                                const OutputErrorOptions& options, bool* estimated) {
  *estimated = options.output_noise_std.empty();
  if (!*estimated) return options.output_noise_std;
  std::vector<double> sum;
  for (const DriveData& d : experiments) {
    const std::vector<double> s = EstimateNoiseStd(d.outputs);
    if (sum.empty()) sum.assign(s.size(), 0.0);
    for (std::size_t c = 0; c < s.size(); ++c) sum[c] += s[c] * s[c];
  }
  for (double& v : sum) v = std::sqrt(v / static_cast<double>(experiments.size()));
  return sum;
}
}  // namespace ilc::identification::internal
