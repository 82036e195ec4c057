#include "ilc/studies/robot_comparison.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

#include "ilc/core/errors.h"
#include "ilc/core/filter.h"
#include "ilc/design/learning_filter.h"
#include "ilc/design/lifted.h"

namespace ilc::studies {

using namespace ::ilc::design;
namespace {

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The two-output mode filter [F1; F2] of the header, zero-order hold.
StateSpace ModeFilter(double mode_hz, double damping, double sample_time) {
  const double w = 2.0 * std::numbers::pi * mode_hz;
  StateSpace f;
  f.A = (Eigen::Matrix2d() << 0.0, 1.0, -w * w, -2.0 * damping * w).finished();
  f.B = Eigen::Vector2d(0.0, 1.0);
  f.C = (Eigen::Matrix2d() << 0.0, w, -w * w, -2.0 * damping * w).finished();
  f.D = Eigen::Vector2d(0.0, 1.0);
  return Discretize(f, sample_time);
}

// The low-pass bank a_k / (s + a_k), one output each, zero-order hold.
StateSpace LowpassBank(const std::vector<double>& corners_hz, double sample_time) {
  const auto k = static_cast<Eigen::Index>(corners_hz.size());
  StateSpace f;
  f.A = Eigen::MatrixXd::Zero(k, k);
  for (Eigen::Index i = 0; i < k; ++i) {
    f.A(i, i) = -2.0 * std::numbers::pi * corners_hz[static_cast<std::size_t>(i)];
  }
  f.B = -f.A.diagonal();
  f.C = Eigen::MatrixXd::Identity(k, k);
  f.D = Eigen::MatrixXd::Zero(k, 1);
  return Discretize(f, sample_time);
}

// y = filter(x) for a discrete SISO-in, two-output, two-state filter; out
// columns 0, 1 receive F1 x, F2 x.
void FilterColumns(const StateSpace& f, const Eigen::Ref<const Eigen::VectorXd>& x,
                   Eigen::Ref<Eigen::MatrixXd> out) {
  const Eigen::Matrix2d A = f.A;
  const Eigen::Vector2d B = f.B;
  const Eigen::Matrix2d C = f.C;
  const Eigen::Vector2d D = f.D;
  Eigen::Vector2d s = Eigen::Vector2d::Zero();
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    out.row(k) = (C * s + D * x(k)).transpose();
    s = A * s + B * x(k);
  }
}

// Closed loops T_1, T_2 of the nominal joints: motor reference -> load.
StateSpace JointClosedLoops(const RobotJointDesign& joints) {
  const JointLearningModel m1 =
      BuildJointLearningModel(joints.joint1, joints.gains1, joints.sample_time);
  const JointLearningModel m2 =
      BuildJointLearningModel(joints.joint2, joints.gains2, joints.sample_time);
  return Append(SelectOutput(m1.closed_loop, 1), SelectOutput(m2.closed_loop, 1));
}

struct FitResult {
  Eigen::MatrixXd theta;  // (2 (3 + K)) x 2
  double cost = 0.0;
};

// Least squares of y (N x 2) on [x_i, F1 x_i, F2 x_i, L_1 x_i .. L_K x_i]
// for i = 1, 2 and one mode (`bank` holds the L_k x_i, N x 2K, input-major);
// cost is the sum over outputs of the relative squared residual.
FitResult FitMode(const Eigen::MatrixXd& x, const Eigen::MatrixXd& bank, const Eigen::MatrixXd& y,
                  double mode_hz, double damping, double sample_time, Eigen::MatrixXd* phi) {
  const StateSpace f = ModeFilter(mode_hz, damping, sample_time);
  const Eigen::Index k = bank.cols() / 2, per = 3 + k;
  for (int i = 0; i < 2; ++i) {
    phi->col(per * i) = x.col(i);
    FilterColumns(f, x.col(i), phi->middleCols(per * i + 1, 2));
    phi->middleCols(per * i + 3, k) = bank.middleCols(k * i, k);
  }
  const Eigen::VectorXd scale = phi->colwise().norm().transpose().cwiseMax(1e-300);
  const Eigen::MatrixXd ps = *phi * scale.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd gram = ps.transpose() * ps;
  const Eigen::MatrixXd rhs = ps.transpose() * y;
  FitResult r;
  const Eigen::MatrixXd ts =
      (gram + 1e-7 * Eigen::MatrixXd::Identity(gram.rows(), gram.cols())).ldlt().solve(rhs);
  r.theta = scale.cwiseInverse().asDiagonal() * ts;
  const Eigen::MatrixXd res = y - ps * ts;
  for (int p = 0; p < 2; ++p) r.cost += res.col(p).squaredNorm() / y.col(p).squaredNorm();
  return r;
}

Eigen::Vector2d Nrmse(const Eigen::MatrixXd& measured, const Eigen::MatrixXd& predicted) {
  Eigen::Vector2d e;
  for (int p = 0; p < 2; ++p) {
    e(p) = (measured.col(p) - predicted.col(p)).norm() / measured.col(p).norm();
  }
  return e;
}

Eigen::MatrixXd Outputs(const robot::SimulationResult& run) {
  Eigen::MatrixXd y(run.delta_prime.size(), 2);
  y.col(0) = run.delta_prime;
  y.col(1) = run.phi_e;
  return y;
}

robot::SimulationInputs InputsFromMatrix(const Eigen::MatrixXd& u) {
  robot::SimulationInputs in;
  in.joint1_correction = u.col(0);
  in.joint2_correction = u.col(1);
  return in;
}

robot::SimulationInputs InputsFromSupervector(const Eigen::VectorXd& u) {
  const Eigen::Index n = u.size() / 2;
  robot::SimulationInputs in;
  in.joint1_correction.resize(n);
  in.joint2_correction.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    in.joint1_correction(k) = u(2 * k);
    in.joint2_correction(k) = u(2 * k + 1);
  }
  return in;
}

// |e|_Q^2 = sum_k delta'_k^2 + rho^2 phi_e,k^2 of a supervector, m^2.
double ErrorCost(const Eigen::VectorXd& e, double rho) {
  double sum = 0.0;
  for (Eigen::Index k = 0; k + 1 < e.size(); k += 2) {
    sum += e(k) * e(k) + rho * rho * e(k + 1) * e(k + 1);
  }
  return sum;
}

// |e|_Q as a tip-equivalent RMS, mm.
double ErrorNormMm(const Eigen::VectorXd& e, double rho) {
  const Eigen::Index n = std::max<Eigen::Index>(e.size() / 2, 1);
  return 1e3 * std::sqrt(ErrorCost(e, rho) / static_cast<double>(n));
}

// Largest violation and number of active bounds of u (supervector).
void CheckBounds(const Eigen::VectorXd& u, const NormOptimalConstraints& c, double* violation,
                 Eigen::Index* active) {
  *violation = 0.0;
  *active = 0;
  const Eigen::Index n = u.size() / 2;
  auto check = [&](double v, double lo, double hi) {
    *violation = std::max({*violation, v - hi, lo - v});
    if (std::isfinite(hi) && std::abs(v - hi) <= 1e-4 * std::abs(hi)) ++*active;
    if (std::isfinite(lo) && std::abs(v - lo) <= 1e-4 * std::abs(lo)) ++*active;
  };
  for (Eigen::Index k = 0; k < n; ++k) {
    for (int i = 0; i < 2; ++i) {
      const double v = u(2 * k + i);
      if (c.u_min.size()) check(v, c.u_min(i), c.u_max(i));
      if (k + 1 < n && c.rate_min.size())
        check(u(2 * (k + 1) + i) - v, c.rate_min(i), c.rate_max(i));
    }
  }
}

ComparisonIteration FromStudy(const RobotStudyIteration& s, double rho) {
  ComparisonIteration it;
  it.iteration = s.iteration;
  it.tip_x_rms_mm = s.summary.tip_x_rms_mm;
  it.tip_x_min_mm = s.summary.tip_x_min_mm;
  it.tip_x_max_mm = s.summary.tip_x_max_mm;
  it.tip_x_peak_to_peak_mm = s.tip_x_peak_to_peak_mm;
  it.error_norm_mm = std::hypot(s.delta_prime_rms_mm, rho * s.phi_e_rms_mrad);
  it.true_tip_x_rms_mm = s.true_tip_x_rms_mm;
  it.true_error_norm_mm = std::hypot(s.true_delta_prime_rms_mm, rho * s.true_phi_e_rms_mrad);
  it.correction1_max_abs = s.correction1_max_abs;
  it.correction2_max_abs = s.correction2_max_abs;
  it.solver_status = "serial";
  return it;
}

nlohmann::json Finite(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

}  // namespace

bool RobotModelFitOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(amplitude1 > 0.0 && amplitude2 > 0.0)) return fail("amplitude1, amplitude2 must be > 0");
  if (!(f_min_hz > 0.0 && f_max_hz > f_min_hz)) return fail("need 0 < f_min_hz < f_max_hz");
  if (!(fade_s >= 0.0)) return fail("fade_s must be >= 0");
  if (!(mode_min_hz > 0.0 && mode_max_hz > mode_min_hz)) {
    return fail("need 0 < mode_min_hz < mode_max_hz");
  }
  if (!(damping_min > 0.0 && damping_max > damping_min && damping_max < 1.0)) {
    return fail("need 0 < damping_min < damping_max < 1");
  }
  return true;
}

bool NormOptimalRobotOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!solver.IsValid(why)) return false;
  if (!(s_weight >= 0.0 && r_weight >= 0.0 && s_weight + r_weight > 0.0)) {
    return fail("s_weight, r_weight must be >= 0 and not both 0");
  }
  if (!(start_hold_s >= 0.0 && start_hold_factor >= 1.0)) {
    return fail("start_hold_s must be >= 0 and start_hold_factor >= 1");
  }
  if (iterations < 0) return fail("iterations must be >= 0");
  if (!(trust_factor >= 1.0 && std::isfinite(trust_factor) &&
        trust_reject_below <= trust_shrink_below && trust_shrink_below <= trust_expand_above)) {
    return fail(internal::Concat(
        "trust region: expected trust_factor >= 1 and trust_reject_below <= trust_shrink_below <= "
        "trust_expand_above, got ", trust_factor, ", ", trust_reject_below, ", ",
        trust_shrink_below, ", ", trust_expand_above));
  }
  if (!(trust_filter_hz >= 0.0) || !(error_filter_hz >= 0.0)) {
    return fail(internal::Concat("error_filter_hz and trust_filter_hz must be >= 0 Hz, got ",
                                 error_filter_hz, ", ", trust_filter_hz));
  }
  if (trust_factor > 1.0 && !(s_weight > 0.0)) {
    return fail("the trust region (trust_factor > 1) scales S: s_weight must be > 0");
  }
  if (!constraints.empty() && solver.backend != NormOptimalBackend::kIpopt) {
    return fail("constraints need solver.backend = kIpopt");
  }
  return constraints.IsValid(2, 2, why);
}

bool ComparisonOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (heights.empty()) return fail("heights must not be empty");
  if (iterations < 1) return fail("iterations must be >= 1");
  if (!(constrained_trust_factor >= 1.0 && std::isfinite(constrained_trust_factor))) {
    return fail(internal::Concat("constrained_trust_factor must be >= 1, got ",
                                 constrained_trust_factor));
  }
  if (!(bound_fraction > 0.0 && rate_bound_fraction > 0.0)) {
    return fail("bound_fraction, rate_bound_fraction must be > 0");
  }
  if (!fit.IsValid(why)) return false;
  return simulation.IsValid(why);
}

Eigen::MatrixXd RobotExcitation(Eigen::Index samples, double sample_time,
                                const RobotModelFitOptions& options, std::uint64_t seed) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "RobotExcitation: ", why);
  const double period = static_cast<double>(samples) * sample_time;
  const double df = 1.0 / period;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * std::numbers::pi);
  Eigen::MatrixXd u = Eigen::MatrixXd::Zero(samples, 2);
  const auto first = static_cast<long>(std::ceil(options.f_min_hz / df));
  const auto last = static_cast<long>(std::floor(options.f_max_hz / df));
  for (long line = first; line <= last; ++line) {
    const int channel = static_cast<int>(line % 2);  // interleaved lines
    const double w = 2.0 * std::numbers::pi * static_cast<double>(line) * df;
    const double ph = phase(rng);
    for (Eigen::Index k = 0; k < samples; ++k) {
      u(k, channel) += std::cos(w * static_cast<double>(k) * sample_time + ph);
    }
  }
  const auto fade = static_cast<Eigen::Index>(std::round(options.fade_s / sample_time));
  for (Eigen::Index k = 0; k < samples; ++k) {
    double gain = 1.0;
    const Eigen::Index edge = std::min(k, samples - 1 - k);
    if (edge < fade) {
      gain = 0.5 - 0.5 * std::cos(std::numbers::pi * static_cast<double>(edge) /
                                  static_cast<double>(fade));
    }
    u.row(k) *= gain;
  }
  const double amp[2] = {options.amplitude1, options.amplitude2};
  for (int i = 0; i < 2; ++i) {
    const double peak = u.col(i).cwiseAbs().maxCoeff();
    if (peak > 0.0) u.col(i) *= amp[i] / peak;
  }
  return u;
}

StateSpace RobotModelStructure(const RobotJointDesign& joints, double mode_hz, double damping,
                               const Eigen::Matrix2d& g, const Eigen::Matrix2d& b1,
                               const Eigen::Matrix2d& b2, const std::vector<double>& lowpass_hz,
                               const Eigen::Ref<const Eigen::MatrixXd>& lowpass) {
  const auto k = static_cast<Eigen::Index>(lowpass_hz.size());
  ILC_CHECK_ARGUMENT(lowpass.rows() == 2 && lowpass.cols() == 2 * k,
                     "RobotModelStructure: lowpass is ", lowpass.rows(), " x ", lowpass.cols(),
                     ", expected 2 x ", 2 * k, " (2 x 2 lowpass_hz.size())");
  const StateSpace t = JointClosedLoops(joints);
  const StateSpace mode = ModeFilter(mode_hz, damping, joints.sample_time);
  StateSpace per_input = mode;  // outputs F1, F2, L_1 .. L_K
  if (k > 0) {
    const StateSpace bank = LowpassBank(lowpass_hz, joints.sample_time);
    per_input = Append(mode, bank);
    // Append gives two inputs; feed both from the one signal.
    per_input.B = per_input.B * Eigen::MatrixXd::Ones(2, 1);
    per_input.D = per_input.D * Eigen::MatrixXd::Ones(2, 1);
  }
  const StateSpace w = Append(per_input, per_input);  // input-major outputs
  Eigen::MatrixXd h(2, 2 * (2 + k));
  for (int i = 0; i < 2; ++i) {
    h.col((2 + k) * i) = b1.col(i);
    h.col((2 + k) * i + 1) = b2.col(i);
    if (k > 0) h.middleCols((2 + k) * i + 2, k) = lowpass.middleCols(k * i, k);
  }
  StateSpace m;
  m.A = w.A;
  m.B = w.B;
  m.C = h * w.C;
  m.D = g + h * w.D;
  m.sample_time = joints.sample_time;
  return Series(t, m);
}

namespace {
Eigen::VectorXd Interleave(const Eigen::VectorXd& delta_prime, const Eigen::VectorXd& phi_e) {
  const Eigen::Index n = delta_prime.size();
  Eigen::VectorXd e(2 * n);
  for (Eigen::Index k = 0; k < n; ++k) {
    e(2 * k) = -delta_prime(k);
    e(2 * k + 1) = -phi_e(k);
  }
  return e;
}
}  // namespace

Eigen::VectorXd RobotErrorSupervector(const robot::SimulationResult& run) {
  return Interleave(run.delta_prime, run.phi_e);
}

IdentifiedRobotModel IdentifyRobotModel(const robot::RobotParameters& plant,
                                        const robot::Reference& reference,
                                        const robot::SimulationOptions& simulation,
                                        const RobotJointDesign& joints,
                                        const robot::SimulationResult& uncorrected,
                                        const RobotModelFitOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "IdentifyRobotModel: ", why);
  const Eigen::Index n = reference.samples();
  ILC_CHECK_ARGUMENT(uncorrected.delta_prime.size() == n,
                     "IdentifyRobotModel: the uncorrected run has ", uncorrected.delta_prime.size(),
                     " samples, the reference ", n);
  const auto start = std::chrono::steady_clock::now();
  const double ts = reference.sample_time;
  const Eigen::MatrixXd y0 = Outputs(uncorrected);

  auto experiment = [&](std::uint64_t seed, Eigen::MatrixXd* u) {
    *u = RobotExcitation(n, ts, options, seed);
    robot::SimulationOptions o = simulation;
    o.progress = {};
    o.sensors.seed = seed;
    const robot::SimulationResult run = robot::Simulate(plant, reference, o, InputsFromMatrix(*u));
    return Eigen::MatrixXd(Outputs(run) - y0);
  };

  IdentifiedRobotModel result;
  Eigen::MatrixXd u_id, u_val;
  const Eigen::MatrixXd y_id = experiment(options.seed, &u_id);
  const Eigen::MatrixXd y_val = experiment(options.seed + 1, &u_val);
  result.simulations = 2;

  const StateSpace t = JointClosedLoops(joints);
  const Eigen::MatrixXd x = Simulate(t, u_id);
  const auto nk = static_cast<Eigen::Index>(options.lowpass_hz.size());
  Eigen::MatrixXd bank(n, 2 * nk);
  if (nk > 0) {
    const StateSpace lp = LowpassBank(options.lowpass_hz, ts);
    for (int i = 0; i < 2; ++i) bank.middleCols(nk * i, nk) = Simulate(lp, x.col(i));
  }
  Eigen::MatrixXd phi(n, 2 * (3 + nk));

  // Coarse grid (geometric in both), then a fine grid around the best.
  auto search = [&](double f_lo, double f_hi, double z_lo, double z_hi, int nf, int nz,
                    double* best_f, double* best_z) {
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < nf; ++i) {
      const double f = f_lo * std::pow(f_hi / f_lo, static_cast<double>(i) / (nf - 1));
      for (int j = 0; j < nz; ++j) {
        const double z = z_lo * std::pow(z_hi / z_lo, static_cast<double>(j) / (nz - 1));
        const FitResult r = FitMode(x, bank, y_id, f, z, ts, &phi);
        if (r.cost < best) {
          best = r.cost;
          *best_f = f;
          *best_z = z;
        }
      }
    }
  };
  const int nf = 60, nz = 20;
  double f0 = 0.0, z0 = 0.0;
  search(options.mode_min_hz, options.mode_max_hz, options.damping_min, options.damping_max, nf, nz,
         &f0, &z0);
  const double fstep = std::pow(options.mode_max_hz / options.mode_min_hz, 1.0 / (nf - 1));
  const double zstep = std::pow(options.damping_max / options.damping_min, 1.0 / (nz - 1));
  double f1 = f0, z1 = z0;
  search(std::max(f0 / fstep, options.mode_min_hz), std::min(f0 * fstep, options.mode_max_hz),
         std::max(z0 / zstep, options.damping_min), std::min(z0 * zstep, options.damping_max), 21,
         21, &f1, &z1);

  const FitResult fit = FitMode(x, bank, y_id, f1, z1, ts, &phi);
  result.mode_hz = f1;
  result.mode_damping = z1;
  result.lowpass_hz = options.lowpass_hz;
  result.lowpass = Eigen::MatrixXd::Zero(2, 2 * nk);
  const Eigen::Index per = 3 + nk;
  for (int p = 0; p < 2; ++p) {
    for (int i = 0; i < 2; ++i) {
      result.g(p, i) = fit.theta(per * i, p);
      result.b1(p, i) = fit.theta(per * i + 1, p);
      result.b2(p, i) = fit.theta(per * i + 2, p);
      for (Eigen::Index q = 0; q < nk; ++q)
        result.lowpass(p, nk * i + q) = fit.theta(per * i + 3 + q, p);
    }
  }
  result.model = RobotModelStructure(joints, f1, z1, result.g, result.b1, result.b2,
                                     result.lowpass_hz, result.lowpass);
  result.fit_nrmse = Nrmse(y_id, Simulate(result.model, u_id));
  result.validation_measured = y_val;
  result.validation_predicted = Simulate(result.model, u_val);
  result.validation_nrmse = Nrmse(y_val, result.validation_predicted);
  result.wall_time_s = Seconds(start);
  return result;
}

double TipLeverArm(const robot::SimulationResult& run) {
  double rho = 0.0;
  for (Eigen::Index k = 0; k < run.tip_reference.rows(); ++k) {
    rho = std::max(rho, std::hypot(run.tip_reference(k, 0) - run.load_reference(k, 0),
                                   run.tip_reference(k, 1)));
  }
  return rho;
}

ComparisonIteration MeasureTrial(int iteration, const robot::SimulationResult& run, double rho) {
  ComparisonIteration it;
  it.iteration = iteration;
  const Eigen::VectorXd& e = run.tip_x_error;
  it.tip_x_rms_mm = 1e3 * std::sqrt(e.squaredNorm() / static_cast<double>(e.size()));
  it.tip_x_min_mm = 1e3 * e.minCoeff();
  it.tip_x_max_mm = 1e3 * e.maxCoeff();
  it.tip_x_peak_to_peak_mm = it.tip_x_max_mm - it.tip_x_min_mm;
  it.error_norm_mm = ErrorNormMm(RobotErrorSupervector(run), rho);
  if (run.tip_x_error_true.size() == e.size()) {
    const Eigen::VectorXd& t = run.tip_x_error_true;
    it.true_tip_x_rms_mm = 1e3 * std::sqrt(t.squaredNorm() / static_cast<double>(t.size()));
    it.true_error_norm_mm = ErrorNormMm(Interleave(run.delta_prime_true, run.phi_e_true), rho);
  }
  return it;
}

ComparisonRun RunNormOptimalRobotIlc(
    const robot::RobotParameters& plant, const robot::Reference& reference,
    const robot::SimulationOptions& simulation, const IdentifiedRobotModel& model,
    const robot::SimulationResult& first, const NormOptimalRobotOptions& options,
    const std::function<void(const ComparisonIteration&)>& on_trial) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "RunNormOptimalRobotIlc: ", why);
  const Eigen::Index n = reference.samples();
  ILC_CHECK_ARGUMENT(first.delta_prime.size() == n, "RunNormOptimalRobotIlc: trial 0 has ",
                     first.delta_prime.size(), " samples, the reference ", n);
  const auto start = std::chrono::steady_clock::now();
  const double rho = TipLeverArm(first);
  // The closed loops' first Markov parameters are small against the
  // product of the matrix norms (motor angle, integrator and load states of
  // very different scales), so the detection threshold is lowered.
  LiftedSystemOptions lifting;
  lifting.zero_tolerance = 1e-14;
  const LiftedSystem lifted(model.model, n, lifting);

  const auto hold =
      static_cast<Eigen::Index>(std::round(options.start_hold_s / reference.sample_time));
  auto weights = [&](double s_weight) {
    NormOptimalWeights w;
    w.Q = Weight::Diagonal(Eigen::Vector2d(1.0, rho * rho));
    Eigen::MatrixXd s = Eigen::MatrixXd::Constant(2, n, s_weight);
    s.leftCols(std::min(hold, n)) *= options.start_hold_factor;
    w.S = Weight::DiagonalPerSample(s);
    if (options.r_weight > 0.0) w.R = Weight::Diagonal(Eigen::Vector2d::Constant(options.r_weight));
    return w;
  };
  double s_weight = options.s_weight;
  NormOptimalIlc ilc(options.solver);
  const NormOptimalSetupSummary setup = ilc.Setup(lifted, weights(s_weight), options.constraints);
  const bool trust = options.trust_factor > 1.0;
  auto cost = [rho](const Eigen::VectorXd& e) { return ErrorCost(e, rho); };

  ComparisonRun out;
  out.method = options.constraints.empty() ? "norm_optimal" : "constrained";
  out.first = first;
  ComparisonIteration it0 = MeasureTrial(0, first, rho);
  it0.solve_time_s = setup.time_s;
  it0.solver_status = "setup";
  out.iterations.push_back(it0);
  if (on_trial) on_trial(it0);

  // Zero-phase 4th-order Butterworth low-pass of a supervector (none for 0 Hz).
  auto lowpass = [&](double hz) {
    std::shared_ptr<SosFilter> f;
    if (hz > 0.0) f = std::make_shared<SosFilter>(ButterworthLowPass(4, hz, 1.0 / reference.sample_time));
    return [f, n](const Eigen::VectorXd& e) {
      if (!f) return e;
      Eigen::MatrixXd m(n, 2);
      for (Eigen::Index k = 0; k < n; ++k) m.row(k) = e.segment<2>(2 * k).transpose();
      const Eigen::MatrixXd filtered = f->FiltFilt(m);
      Eigen::VectorXd out(e.size());
      for (Eigen::Index k = 0; k < n; ++k) out.segment<2>(2 * k) = filtered.row(k).transpose();
      return out;
    };
  };
  const auto learn_filter = lowpass(options.error_filter_hz);
  const auto trust_filter = lowpass(options.trust_filter_hz);

  // (u, e, e_learn, e_trust) of the accepted trial the next update starts from.
  Eigen::VectorXd u = Eigen::VectorXd::Zero(2 * n), u_next, du_effect;
  Eigen::VectorXd e = RobotErrorSupervector(first), e_learn = learn_filter(e), e_trust = trust_filter(e);
  robot::SimulationResult run = first;
  for (int j = 0; j < options.iterations; ++j) {
    const NormOptimalSummary summary = ilc.Update(u, e_learn, &u_next);
    lifted.Apply(u_next - u, &du_effect);
    const double predicted = ErrorNormMm(e - du_effect, rho);
    const double predicted_decrease = cost(e_trust) - cost(e_trust - trust_filter(du_effect));
    robot::SimulationOptions o = simulation;
    o.progress = {};
    o.sensors.seed = simulation.sensors.seed + static_cast<std::uint64_t>(j + 1);
    run = robot::Simulate(plant, reference, o, InputsFromSupervector(u_next));
    ComparisonIteration it = MeasureTrial(j + 1, run, rho);
    it.predicted_error_norm_mm = predicted;
    it.solve_time_s = summary.time_s;
    it.solver_status = ToString(summary.termination);
    it.s_weight = s_weight;
    CheckBounds(u_next, options.constraints, &it.constraint_violation, &it.active_bounds);
    for (Eigen::Index k = 0; k < n; ++k) {
      it.correction1_max_abs = std::max(it.correction1_max_abs, std::abs(u_next(2 * k)));
      it.correction2_max_abs = std::max(it.correction2_max_abs, std::abs(u_next(2 * k + 1)));
    }
    const Eigen::VectorXd e_next = RobotErrorSupervector(run), e_trust_next = trust_filter(e_next);
    it.trust_ratio = predicted_decrease > 0.0
                         ? (cost(e_trust) - cost(e_trust_next)) / predicted_decrease
                         : std::numeric_limits<double>::quiet_NaN();
    // NaN (no decrease predicted) counts as a failed step.
    const bool failed = !(it.trust_ratio >= options.trust_reject_below);
    it.rejected = trust && failed;
    if (!it.rejected) {
      u = u_next;
      e = e_next;
      e_trust = e_trust_next;
      e_learn = learn_filter(e_next);
    }
    if (trust && j + 1 < options.iterations) {
      double next = s_weight;
      if (failed || it.trust_ratio < options.trust_shrink_below) {
        next = s_weight * options.trust_factor;
      } else if (it.trust_ratio > options.trust_expand_above) {
        next = std::max(options.s_weight, s_weight / options.trust_factor);
      }
      if (next != s_weight) {
        s_weight = next;
        ilc.Setup(lifted, weights(s_weight), options.constraints);
      }
    }
    out.iterations.push_back(it);
    if (on_trial) on_trial(it);
  }
  out.last = run;
  out.wall_time_s = Seconds(start);
  return out;
}

Eigen::Vector2d EstimateResidualMode(const robot::SimulationResult& run, double t0_s, double t1_s) {
  std::vector<Eigen::Index> rows;
  for (Eigen::Index k = 0; k < run.time.size(); ++k) {
    if (run.time(k) >= t0_s && run.time(k) <= t1_s) rows.push_back(k);
  }
  ILC_CHECK_ARGUMENT(rows.size() >= 100, "EstimateResidualMode: the window [", t0_s, ", ", t1_s,
                     "] s holds ", rows.size(), " samples, expected >= 100");
  const auto m = static_cast<Eigen::Index>(rows.size());
  Eigen::VectorXd y(m), t(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    y(i) = run.tip_x_error(rows[static_cast<std::size_t>(i)]);
    t(i) = run.time(rows[static_cast<std::size_t>(i)]) - run.time(rows.front());
  }
  Eigen::MatrixXd phi(m, 4);
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector2d mode(0.0, 0.0);
  for (int i = 0; i <= 350; ++i) {
    const double f = 2.5 + 0.01 * i, w = 2.0 * std::numbers::pi * f;
    for (int j = 0; j < 30; ++j) {
      const double z = 0.005 * std::pow(40.0, j / 29.0);
      const double wd = w * std::sqrt(1.0 - z * z);
      for (Eigen::Index k = 0; k < m; ++k) {
        const double decay = std::exp(-z * w * t(k));
        phi(k, 0) = decay * std::cos(wd * t(k));
        phi(k, 1) = decay * std::sin(wd * t(k));
        phi(k, 2) = 1.0;
        phi(k, 3) = t(k);
      }
      const Eigen::Vector4d c = (phi.transpose() * phi).ldlt().solve(phi.transpose() * y);
      const double cost = (y - phi * c).squaredNorm();
      if (cost < best) {
        best = cost;
        mode = Eigen::Vector2d(f, z);
      }
    }
  }
  return mode;
}

robot::Reference ShapeJoint6Reference(const robot::Reference& reference,
                                      const InputShaper& shaper) {
  robot::Reference r = reference;
  constexpr int kB6 = 7;
  r.q.col(kB6) = ApplyShaper(shaper, reference.q.col(kB6), reference.sample_time);
  r.qd.col(kB6) = ApplyShaper(shaper, reference.qd.col(kB6), reference.sample_time);
  r.qdd.col(kB6) = ApplyShaper(shaper, reference.qdd.col(kB6), reference.sample_time);
  return r;
}

ComparisonResult RunComparison(const robot::RobotParameters& plant,
                               const ComparisonOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "RunComparison: ", why);
  const auto start = std::chrono::steady_clock::now();
  auto say = [&](const std::string& m) {
    if (options.progress) options.progress(m);
  };
  const robot::RobotModel plant_model(plant, options.simulation.payload);
  const double rate = options.simulation.controller.rate_hz;
  robot::SimulationOptions sim = options.simulation;
  sim.progress = {};

  struct Prepared {
    robot::Reference reference;
    RobotJointDesign joints;
    robot::SimulationResult first;
    IdentifiedRobotModel model;
  };
  auto prepare = [&](double height) {
    Prepared p;
    robot::TaskOptions task = options.task;
    task.height_m = height;
    p.reference = robot::BuildTaskReference(plant_model, task, rate);
    p.joints = BuildRobotJointDesign(plant, p.reference, sim);
    p.first = robot::Simulate(plant, p.reference, sim);
    say(internal::Concat("height ", height, " m: trial 0 tip X RMS ",
                         1e3 * std::sqrt(p.first.tip_x_error.squaredNorm() /
                                         static_cast<double>(p.first.tip_x_error.size())),
                         " mm; identifying"));
    p.model = IdentifyRobotModel(plant, p.reference, sim, p.joints, p.first, options.fit);
    say(internal::Concat("height ", height, " m: mode ", p.model.mode_hz, " Hz, damping ",
                         p.model.mode_damping, ", validation NRMSE delta' ",
                         p.model.validation_nrmse(0), ", phi_e ", p.model.validation_nrmse(1)));
    return p;
  };

  ComparisonResult result;
  // The shapers are tuned once, at shaper_height_m.
  std::vector<Prepared> prepared;
  for (double h : options.heights) prepared.push_back(prepare(h));
  double shaper_f = 0.0, shaper_z = 0.0;
  if (options.run_shaping) {
    // Trial 0 at the shaper height: its free vibration in the dwell.
    robot::SimulationResult first;
    bool found = false;
    for (std::size_t i = 0; i < options.heights.size(); ++i) {
      if (std::abs(options.heights[i] - options.shaper_height_m) < 1e-9) {
        first = prepared[i].first;
        found = true;
      }
    }
    if (!found) {
      robot::TaskOptions task = options.task;
      task.height_m = options.shaper_height_m;
      first = robot::Simulate(plant, robot::BuildTaskReference(plant_model, task, rate), sim);
    }
    const double dwell_start = options.task.still_s + options.task.move_s;
    const Eigen::Vector2d mode =
        EstimateResidualMode(first, dwell_start + 0.05, dwell_start + options.task.dwell_s);
    shaper_f = mode(0);
    shaper_z = mode(1);
    result.shaper_mode_hz = shaper_f;
    result.shaper_damping = shaper_z;
    say(internal::Concat("shapers tuned at ", options.shaper_height_m,
                         " m to the dwell vibration: ", shaper_f, " Hz, damping ", shaper_z));
    result.zv = DesignShaper(ShaperKind::kZv, shaper_f, shaper_z);
    result.zvd = DesignShaper(ShaperKind::kZvd, shaper_f, shaper_z);
  }

  auto report = [&](const std::string& method, double h) {
    return [&, method, h](const ComparisonIteration& it) {
      say(internal::Concat(
          method, " at ", h, " m, trial ", it.iteration, ": tip X RMS ", it.tip_x_rms_mm,
          " mm, min ", it.tip_x_min_mm, ", max ", it.tip_x_max_mm,
          (it.constraint_violation > 0.0 ? " violation " : ""),
          (it.constraint_violation > 0.0 ? std::to_string(it.constraint_violation) : std::string()),
          ", solve ", it.solve_time_s, " s"));
    };
  };

  for (std::size_t hi = 0; hi < options.heights.size(); ++hi) {
    const double h = options.heights[hi];
    Prepared& p = prepared[hi];
    ComparisonHeight out;
    out.height_m = h;
    out.model = p.model;
    out.rho_m = TipLeverArm(p.first);

    if (options.run_paper) {
      RobotStudyOptions so;
      so.task = options.task;
      so.task.height_m = h;
      so.simulation = sim;
      so.iterations = options.iterations;
      auto cb = report("paper", h);
      const double rho = out.rho_m;
      so.on_trial = [&](const RobotStudyIteration& s) { cb(FromStudy(s, rho)); };
      const auto t0 = std::chrono::steady_clock::now();
      const RobotStudyResult study = RunRobotStudy(plant, so);
      ComparisonRun run;
      run.method = "paper";
      run.height_m = h;
      for (const RobotStudyIteration& s : study.iterations)
        run.iterations.push_back(FromStudy(s, rho));
      run.first = study.first;
      run.last = study.last;
      run.wall_time_s = Seconds(t0);
      out.runs.push_back(std::move(run));
    }

    ComparisonRun unconstrained;
    if (options.run_norm_optimal || options.run_constrained) {
      NormOptimalRobotOptions no = options.norm_optimal;
      no.iterations = options.iterations;
      no.constraints = {};
      if (no.solver.backend == NormOptimalBackend::kIpopt)
        no.solver.backend = NormOptimalBackend::kRiccati;
      unconstrained = RunNormOptimalRobotIlc(plant, p.reference, sim, p.model, p.first, no,
                                             report("norm_optimal", h));
      unconstrained.height_m = h;
    }
    if (options.run_constrained) {
      // Bounds: fractions of the unconstrained law's extremes.
      NormOptimalRobotOptions co = options.norm_optimal;
      co.iterations = options.iterations;
      co.solver.backend = NormOptimalBackend::kIpopt;
      co.solver.ipopt_numeric_options.emplace("bound_relax_factor", 0.0);
      co.trust_factor = options.constrained_trust_factor;
      Eigen::Vector2d umax = Eigen::Vector2d::Zero(), rmax = Eigen::Vector2d::Zero();
      for (const ComparisonIteration& it : unconstrained.iterations) {
        umax(0) = std::max(umax(0), it.correction1_max_abs);
        umax(1) = std::max(umax(1), it.correction2_max_abs);
      }
      const robot::SimulationResult& last = unconstrained.last;
      for (Eigen::Index k = 0; k + 1 < last.motor_reference.rows(); ++k) {
        // The corrections are q_mr - q_md; their rate is the change of q_mr
        // minus that of the uncorrected run's q_md (same reference).
        for (int i = 0; i < 2; ++i) {
          const double r1 = last.motor_reference(k + 1, i) - last.motor_reference(k, i);
          const double r0 = p.first.motor_reference(k + 1, i) - p.first.motor_reference(k, i);
          rmax(i) = std::max(rmax(i), std::abs(r1 - r0));
        }
      }
      co.constraints.u_max = options.bound_fraction * umax;
      co.constraints.u_min = -co.constraints.u_max;
      co.constraints.rate_max = options.rate_bound_fraction * rmax;
      co.constraints.rate_min = -co.constraints.rate_max;
      out.constraints = co.constraints;
      ComparisonRun run = RunNormOptimalRobotIlc(plant, p.reference, sim, p.model, p.first, co,
                                                 report("constrained", h));
      run.height_m = h;
      if (options.run_norm_optimal) out.runs.push_back(std::move(unconstrained));
      out.runs.push_back(std::move(run));
    } else if (options.run_norm_optimal) {
      out.runs.push_back(std::move(unconstrained));
    }

    if (options.run_shaping) {
      for (const InputShaper* shaper : {&result.zv, &result.zvd}) {
        const auto t0 = std::chrono::steady_clock::now();
        ComparisonRun run;
        run.method = ToString(shaper->kind);
        run.height_m = h;
        run.first = robot::Simulate(plant, ShapeJoint6Reference(p.reference, *shaper), sim);
        run.last = run.first;
        ComparisonIteration it = MeasureTrial(0, run.first, out.rho_m);
        it.solver_status = "shaped";
        run.iterations.push_back(it);
        report(run.method, h)(it);
        run.wall_time_s = Seconds(t0);
        out.runs.push_back(std::move(run));
      }
    }
    result.heights.push_back(std::move(out));
  }
  result.wall_time_s = Seconds(start);
  return result;
}

nlohmann::json ComparisonSummaryJson(const ComparisonResult& result,
                                     const ComparisonOptions& options) {
  nlohmann::json j;
  j["options"] = {{"heights", options.heights},
                  {"iterations", options.iterations},
                  {"tracker_noise_m", options.simulation.sensors.tracker_noise_m},
                  {"seed", options.simulation.sensors.seed},
                  {"shaper_height_m", options.shaper_height_m},
                  {"s_weight", options.norm_optimal.s_weight},
                  {"r_weight", options.norm_optimal.r_weight},
                  {"backend", ToString(options.norm_optimal.solver.backend)},
                  {"bound_fraction", options.bound_fraction},
                  {"constrained_trust_factor", options.constrained_trust_factor},
                  {"rate_bound_fraction", options.rate_bound_fraction}};
  auto shaper_json = [](const InputShaper& s) {
    return nlohmann::json{
        {"frequency_hz", s.frequency_hz},
        {"damping", s.damping},
        {"times_s", std::vector<double>(s.times.data(), s.times.data() + s.times.size())},
        {"amplitudes",
         std::vector<double>(s.amplitudes.data(), s.amplitudes.data() + s.amplitudes.size())}};
  };
  if (result.zv.times.size())
    j["shapers"] = {{"zv", shaper_json(result.zv)}, {"zvd", shaper_json(result.zvd)}};

  nlohmann::json heights = nlohmann::json::array();
  nlohmann::json targets = nlohmann::json::array();
  const double tolerance = options.norm_optimal.solver.ipopt_tolerance;
  for (const ComparisonHeight& h : result.heights) {
    nlohmann::json hj;
    hj["height_m"] = h.height_m;
    hj["tip_lever_arm_m"] = h.rho_m;
    const IdentifiedRobotModel& m = h.model;
    auto mat = [](const Eigen::Matrix2d& a) {
      return nlohmann::json{{a(0, 0), a(0, 1)}, {a(1, 0), a(1, 1)}};
    };
    hj["model"] = {{"mode_hz", m.mode_hz},
                   {"mode_damping", m.mode_damping},
                   {"states", m.model.states()},
                   {"g", mat(m.g)},
                   {"b1", mat(m.b1)},
                   {"b2", mat(m.b2)},
                   {"fit_nrmse", {{"delta_prime", m.fit_nrmse(0)}, {"phi_e", m.fit_nrmse(1)}}},
                   {"validation_nrmse",
                    {{"delta_prime", m.validation_nrmse(0)}, {"phi_e", m.validation_nrmse(1)}}},
                   {"simulations", m.simulations},
                   {"wall_time_s", m.wall_time_s}};
    if (h.constraints.u_max.size()) {
      hj["constraints"] = {{"u_max", {h.constraints.u_max(0), h.constraints.u_max(1)}},
                           {"rate_max", {h.constraints.rate_max(0), h.constraints.rate_max(1)}}};
    }
    nlohmann::json methods = nlohmann::json::object();
    const ComparisonRun* paper = nullptr;
    const ComparisonRun* no = nullptr;
    const ComparisonRun* cno = nullptr;
    for (const ComparisonRun& r : h.runs) {
      if (r.method == "paper") paper = &r;
      if (r.method == "norm_optimal") no = &r;
      if (r.method == "constrained") cno = &r;
      nlohmann::json its = nlohmann::json::array();
      for (const ComparisonIteration& it : r.iterations) {
        its.push_back({{"iteration", it.iteration},
                       {"tip_x_rms_mm", it.tip_x_rms_mm},
                       {"tip_x_min_mm", it.tip_x_min_mm},
                       {"tip_x_max_mm", it.tip_x_max_mm},
                       {"tip_x_peak_to_peak_mm", it.tip_x_peak_to_peak_mm},
                       {"error_norm_mm", it.error_norm_mm},
                       {"true_tip_x_rms_mm", it.true_tip_x_rms_mm},
                       {"true_error_norm_mm", it.true_error_norm_mm},
                       {"predicted_error_norm_mm", Finite(it.predicted_error_norm_mm)},
                       {"constraint_violation", it.constraint_violation},
                       {"active_bounds", it.active_bounds},
                       {"solve_time_s", it.solve_time_s},
                       {"solver_status", it.solver_status},
                       {"s_weight", Finite(it.s_weight)},
                       {"trust_ratio", Finite(it.trust_ratio)},
                       {"rejected", it.rejected},
                       {"correction1_max_abs", it.correction1_max_abs},
                       {"correction2_max_abs", it.correction2_max_abs}});
      }
      methods[r.method] = {{"iterations", its}, {"wall_time_s", r.wall_time_s}};
    }
    hj["methods"] = methods;
    heights.push_back(hj);

    // Issue 6's targets at this height.
    // Largest rise of a trial's number over the previous trial's, %.
    auto max_rise = [](const ComparisonRun& r, double ComparisonIteration::*value) {
      double worst = 0.0;
      for (std::size_t k = 1; k < r.iterations.size(); ++k) {
        const double a = r.iterations[k - 1].*value, b = r.iterations[k].*value;
        if (a > 0.0) worst = std::max(worst, 100.0 * (b / a - 1.0));
      }
      return worst;
    };
    if (paper && no) {
      const double paper_final = paper->iterations.back().tip_x_rms_mm;
      int reach = -1;
      for (const ComparisonIteration& it : no->iterations) {
        if (it.tip_x_rms_mm <= paper_final) {
          reach = it.iteration;
          break;
        }
      }
      const double ratio = no->iterations.back().tip_x_rms_mm / paper_final;
      targets.push_back(
          {{"height_m", h.height_m},
           {"target", "norm-optimal reaches the paper's final RMS within 3 iterations"},
           {"paper_final_rms_mm", paper_final},
           {"first_iteration_reaching", reach},
           {"met", reach >= 0 && reach <= 3}});
      targets.push_back({{"height_m", h.height_m},
                         {"target", "norm-optimal final RMS at most half the paper's"},
                         {"ratio", ratio},
                         {"met", ratio <= 0.5}});
    }
    if (cno) {
      double worst = 0.0;
      for (const ComparisonIteration& it : cno->iterations)
        worst = std::max(worst, it.constraint_violation);
      targets.push_back({{"height_m", h.height_m},
                         {"target", "constrained law never violates its bounds"},
                         {"max_violation", worst},
                         {"tolerance", tolerance},
                         {"met", worst <= tolerance}});
    }
    for (const ComparisonRun* r : {no, cno}) {
      if (!r) continue;
      const double tip = max_rise(*r, &ComparisonIteration::tip_x_rms_mm);
      const double norm = max_rise(*r, &ComparisonIteration::error_norm_mm);
      const double true_tip = max_rise(*r, &ComparisonIteration::true_tip_x_rms_mm);
      const double true_norm = max_rise(*r, &ComparisonIteration::true_error_norm_mm);
      targets.push_back(
          {{"height_m", h.height_m},
           {"target", r->method + ": no iteration raises the error norm by more than 2 %"},
           {"max_rise_true_tip_rms_percent", true_tip},
           {"max_rise_true_learned_norm_percent", true_norm},
           {"max_rise_tip_rms_percent", tip},
           {"max_rise_learned_norm_percent", norm},
           {"judged_on", "the noise-free errors (true_*): the measured ones add each trial's fresh "
                         "tracker noise, whose RMS alone differs by ~1.4 % (1 sigma) between "
                         "two trials at the noise floor"},
           {"met", true_tip <= 2.0 && true_norm <= 2.0}});
    }
  }
  j["heights"] = heights;
  j["targets"] = targets;
  j["wall_time_s"] = result.wall_time_s;
  return j;
}

std::string ComparisonReport(const ComparisonResult& result) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(3);
  for (const ComparisonHeight& h : result.heights) {
    s << "height " << h.height_m << " m (mode " << h.model.mode_hz << " Hz, damping "
      << h.model.mode_damping << ", validation NRMSE " << h.model.validation_nrmse(0) << " / "
      << h.model.validation_nrmse(1)
      << "): tip X RMS measured (noise-free), mm; * a trial the trust region rejected\n";
    std::size_t rows = 0;
    for (const ComparisonRun& r : h.runs) rows = std::max(rows, r.iterations.size());
    s << "  iter";
    for (const ComparisonRun& r : h.runs) s << std::setw(17) << r.method;
    s << "\n";
    for (std::size_t k = 0; k < rows; ++k) {
      s << "  " << std::setw(4) << k;
      for (const ComparisonRun& r : h.runs) {
        std::ostringstream cell;
        cell << std::fixed << std::setprecision(3);
        if (k < r.iterations.size()) {
          const ComparisonIteration& it = r.iterations[k];
          cell << it.tip_x_rms_mm << " (" << it.true_tip_x_rms_mm << ")" << (it.rejected ? "*" : " ");
        }
        s << std::setw(17) << cell.str();
      }
      s << "\n";
    }
  }
  return s.str();
}

Figure ComparisonRmsFigure(const ComparisonResult& result) {
  Figure f;
  f.title = "Tip X RMS per iteration";
  f.columns = result.heights.size() > 1 ? 2 : 1;
  for (const ComparisonHeight& h : result.heights) {
    PlotPanel& p = f.AddPanel(internal::Concat("z_h = ", h.height_m, " m"),
                              PlotAxis::Make("iteration"), PlotAxis::Make("tip X RMS", "mm", true));
    for (const ComparisonRun& r : h.runs) {
      const auto n = static_cast<Eigen::Index>(r.iterations.size());
      Eigen::VectorXd it(n), y(n);
      for (Eigen::Index k = 0; k < n; ++k) {
        it(k) = r.iterations[static_cast<std::size_t>(k)].iteration;
        y(k) = r.iterations[static_cast<std::size_t>(k)].tip_x_rms_mm;
      }
      // One colour per method (colour-blind-safe palette), its noise-free
      // line in the same colour.
      const std::string color = r.method == "paper"          ? "#9400d3"
                                : r.method == "norm_optimal" ? "#009e73"
                                : r.method == "constrained"  ? "#0072b2"
                                : r.method == "zv"           ? "#e69f00"
                                                             : "#d55e00";
      if (n == 1) {
        PlotSeries& dot = p.AddScatter(r.method, it, y);
        dot.point_size = 1.5;
        dot.color = color;
      } else {
        PlotSeries& line = p.AddLine(r.method, it, y);
        line.style = SeriesStyle::kLinesPoints;
        line.color = color;
        // What the law left without the tracker noise (the measured RMS of
        // a converged law is the noise's 20 um).
        Eigen::VectorXd truth(n);
        for (Eigen::Index k = 0; k < n; ++k)
          truth(k) = r.iterations[static_cast<std::size_t>(k)].true_tip_x_rms_mm;
        PlotSeries& clean = p.AddLine(r.method + ", noise-free", it, truth);
        clean.line_width = 0.8;
        clean.color = color;
      }
    }
  }
  return f;
}

Figure ComparisonErrorFigure(const ComparisonHeight& h) {
  Figure f;
  f.title = internal::Concat("Tip X error, first and last trial, z_h = ", h.height_m, " m");
  PlotPanel& p = f.AddPanel("", PlotAxis::Make("time", "s"), PlotAxis::Make("tip X error", "mm"));
  bool first_done = false;
  for (const ComparisonRun& r : h.runs) {
    if (!first_done) {
      p.AddLine("trial 0", r.first.time, 1e3 * r.first.tip_x_error);
      first_done = true;
    }
    const std::string label =
        r.iterations.size() > 1
            ? internal::Concat(r.method, ", trial ", r.iterations.back().iteration)
            : r.method;
    p.AddLine(label, r.last.time, 1e3 * r.last.tip_x_error);
  }
  return f;
}

}  // namespace ilc::studies
