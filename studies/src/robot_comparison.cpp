#include "ilc/studies/robot_comparison.h"

#include "design_config.h"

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
#include "ilc/design/learning_law.h"
#include "ilc/design/lifted.h"
#include "ilc/identification/damped_sinusoid.h"
#include "ilc/identification/modal_model.h"
#include "ilc/studies/trial_loop.h"

namespace ilc::studies {

using namespace ::ilc::design;
namespace {

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Closed loops T_1, T_2 of the nominal joints: motor reference -> load.
StateSpace JointClosedLoops(const RobotJointDesign& joints) {
  const JointLearningModel m1 =
      BuildJointLearningModel(joints.joint1, joints.gains1, joints.sample_time);
  const JointLearningModel m2 =
      BuildJointLearningModel(joints.joint2, joints.gains2, joints.sample_time);
  return Append(SelectOutput(m1.closed_loop, 1), SelectOutput(m2.closed_loop, 1));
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
  const auto constrained_backend = [](NormOptimalBackend b) {
    return b == NormOptimalBackend::kIpopt || b == NormOptimalBackend::kInteriorPoint;
  };
  if (!constraints.empty() && !constrained_backend(solver.backend)) {
    return fail(internal::Concat("constraints need backend ipm or ipopt, got ",
                                 ToString(solver.backend)));
  }
  if (cross_check) {
    if (!constraints.empty() && !constrained_backend(cross_check->backend)) {
      return fail(internal::Concat("constraints need backend ipm or ipopt, the cross-check has ",
                                   ToString(cross_check->backend)));
    }
    if (!cross_check->IsValid(why)) return false;
  }
  if (!solver.IsValid(why)) return false;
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
  if (constrained_backend != NormOptimalBackend::kIpopt &&
      constrained_backend != NormOptimalBackend::kInteriorPoint) {
    return fail(internal::Concat("constrained_backend must be ipopt or ipm, got ",
                                 ToString(constrained_backend)));
  }
  if (!norm_optimal.solver.IsValid(why)) return false;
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
  identification::ModalModel m;
  m.sample_time = joints.sample_time;
  m.mode_hz = mode_hz;
  m.damping = damping;
  m.g = g;
  m.b1 = b1;
  m.b2 = b2;
  m.lowpass_hz = lowpass_hz;
  m.lowpass = lowpass;
  return Series(JointClosedLoops(joints), identification::ModalModelStateSpace(m));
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

  // The estimator sees the nominal closed loops' load responses x_i = T_i r_qi.
  const Eigen::MatrixXd x = Simulate(JointClosedLoops(joints), u_id);
  identification::ModalModelOptions fit;
  fit.mode_min_hz = options.mode_min_hz;
  fit.mode_max_hz = options.mode_max_hz;
  fit.damping_min = options.damping_min;
  fit.damping_max = options.damping_max;
  fit.lowpass_hz = options.lowpass_hz;
  const identification::ModalModel estimate =
      identification::EstimateModalModel(x, y_id, ts, fit).model;
  result.mode_hz = estimate.mode_hz;
  result.mode_damping = estimate.damping;
  result.g = estimate.g;
  result.b1 = estimate.b1;
  result.b2 = estimate.b2;
  result.lowpass_hz = estimate.lowpass_hz;
  result.lowpass = estimate.lowpass;
  result.model = RobotModelStructure(joints, result.mode_hz, result.mode_damping, result.g,
                                     result.b1, result.b2, result.lowpass_hz, result.lowpass);
  result.fit_nrmse = identification::NormalizedRmsError(y_id, Simulate(result.model, u_id));
  result.validation_measured = y_val;
  result.validation_predicted = Simulate(result.model, u_val);
  result.validation_nrmse = identification::NormalizedRmsError(y_val, result.validation_predicted);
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

namespace {

// A norm-optimal law whose every update is solved a second time by another
// law (another backend) from the same data; the first law's corrections are
// the ones returned. The second solve runs first, because u_next may alias
// u_j.
class CrossCheckedLaw final : public LearningLaw {
 public:
  CrossCheckedLaw(NormOptimalLaw* law, NormOptimalLaw* check) : law_(law), check_(check) {}
  const char* name() const override { return law_->name(); }
  Eigen::Index samples() const override { return law_->samples(); }
  Eigen::Index inputs() const override { return law_->inputs(); }
  Eigen::Index outputs() const override { return law_->outputs(); }
  bool NeedsOutput() const override { return law_->NeedsOutput(); }

  void Reweight(const NormOptimalWeights& weights) {
    law_->Reweight(weights);
    if (check_) check_->Reweight(weights);
  }
  /// The last update of the cross-check, max |its u_next - the law's
  /// u_next|, and both corrections' objectives J (evaluated here, the same
  /// way for both: the predicted error e_j - G du, du and u_next in Q, S, R).
  const LearningLawSummary& check_summary() const { return check_summary_; }
  double max_difference() const { return max_difference_; }
  double objective() const { return objective_; }
  double check_objective() const { return check_objective_; }

 protected:
  LearningLawSummary DoUpdate(const Eigen::Ref<const Eigen::MatrixXd>& u_j,
                              const Eigen::Ref<const Eigen::MatrixXd>& e_j,
                              const Eigen::Ref<const Eigen::MatrixXd>& y_j,
                              Eigen::MatrixXd* u_next) override {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    if (!check_) return law_->Update(u_j, e_j, y_j, u_next);
    check_summary_ = check_->Update(u_j, e_j, y_j, &check_next_);
    u_j_ = u_j;  // u_next may alias u_j
    e_j_ = e_j;
    const LearningLawSummary summary = law_->Update(u_j, e_j, y_j, u_next);
    const bool both = check_summary_.IsUsable() && summary.IsUsable();
    max_difference_ = both ? (check_next_ - *u_next).cwiseAbs().maxCoeff() : nan;
    objective_ = summary.IsUsable() ? Objective(*u_next) : nan;
    check_objective_ = check_summary_.IsUsable() ? Objective(check_next_) : nan;
    return summary;
  }

 private:
  // J(u_next) = sum_k |e_j[k] - (G du)[k]|_Q^2 + |du[k]|_S^2 + |u_next[k]|_R^2
  // (norm_optimal.h) with du = u_next - u_j, over every sample.
  double Objective(const Eigen::MatrixXd& u_next) {
    const NormOptimalWeights& w = law_->options().weights;
    du_ = ToSupervector(u_next - u_j_);
    law_->system().Apply(du_, &g_du_);
    const Eigen::VectorXd e = ToSupervector(e_j_) - g_du_;
    const Eigen::VectorXd u = ToSupervector(u_next);
    const Eigen::Index p = law_->outputs(), m = law_->inputs();
    double j = 0.0;
    for (Eigen::Index k = 0; k < law_->samples(); ++k) {
      const auto ek = e.segment(k * p, p);
      j += ek.dot(w.Q.At(k) * ek);
      const auto dk = du_.segment(k * m, m);
      if (!w.S.IsZero()) j += dk.dot(w.S.At(k) * dk);
      const auto uk = u.segment(k * m, m);
      if (!w.R.IsZero()) j += uk.dot(w.R.At(k) * uk);
    }
    return j;
  }

  NormOptimalLaw* law_;
  NormOptimalLaw* check_;  // null: no cross-check
  LearningLawSummary check_summary_;
  Eigen::MatrixXd check_next_, u_j_, e_j_;
  Eigen::VectorXd du_, g_du_;
  double max_difference_ = std::numeric_limits<double>::quiet_NaN();
  double objective_ = std::numeric_limits<double>::quiet_NaN();
  double check_objective_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace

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
  NormOptimalLawOptions law_options;
  law_options.solver = options.solver;
  law_options.weights = weights(s_weight);
  law_options.constraints = options.constraints;
  NormOptimalLaw primary(lifted, law_options);
  std::optional<NormOptimalLaw> check;
  if (options.cross_check) {
    NormOptimalLawOptions check_options = law_options;
    check_options.solver = *options.cross_check;
    check.emplace(lifted, check_options);
  }
  CrossCheckedLaw law(&primary, check ? &*check : nullptr);
  const NormOptimalSetupSummary setup = primary.setup();
  const bool trust = options.trust_factor > 1.0;
  auto cost = [rho](const Eigen::MatrixXd& e) { return ErrorCost(ToSupervector(e), rho); };

  ComparisonRun out;
  out.method = options.constraints.empty() ? "norm_optimal" : "constrained";
  out.first = first;

  // Zero-phase 4th-order Butterworth low-pass of an N x 2 signal (none for 0 Hz).
  auto lowpass = [&](double hz) {
    std::shared_ptr<SosFilter> f;
    if (hz > 0.0) f = std::make_shared<SosFilter>(ButterworthLowPass(4, hz, 1.0 / reference.sample_time));
    return [f](const Eigen::MatrixXd& e) -> Eigen::MatrixXd {
      if (!f) return e;
      return f->FiltFilt(e);
    };
  };
  const auto learn_filter = lowpass(options.error_filter_hz);
  const auto trust_filter = lowpass(options.trust_filter_hz);

  robot::SimulationOptions trial_simulation = simulation;
  trial_simulation.progress = {};
  RobotTrialPlant robot_plant(plant, reference, trial_simulation);
  robot_plant.SetFirstTrial(first);
  TrialLoopOptions loop;
  loop.trials = options.iterations + 1;
  loop.divergence_factor = 0.0;
  loop.stop_on_law_failure = false;
  TrialLoopHooks hooks;
  hooks.learning_error = learn_filter;
  ComparisonIteration judged;  // the numbers of the trial the accept hook judged
  // The trust region: the trial's measured decrease of |F_t e|_Q^2 against
  // the model's prediction for the update that made it, from its base.
  hooks.accept = [&](const TrialRecord& t, const TrialRecord& base) {
    Eigen::VectorXd du_effect;
    lifted.Apply(ToSupervector(t.input - base.input), &du_effect);
    const double predicted = ErrorNormMm(ToSupervector(base.error) - du_effect, rho);
    const Eigen::MatrixXd e_trust = trust_filter(base.error);
    const double predicted_decrease =
        cost(e_trust) - cost(e_trust - trust_filter(FromSupervector(du_effect, n, 2)));
    ComparisonIteration it = MeasureTrial(t.trial, robot_plant.last_run(), rho);
    it.predicted_error_norm_mm = predicted;
    it.solve_time_s = t.update.time_s;
    it.solver_status = ToString(t.update.norm_optimal->termination);
    it.solver_backend = ToString(t.update.norm_optimal->backend);
    it.solver_iterations = t.update.norm_optimal->iterations;
    if (check) {
      const LearningLawSummary& c = law.check_summary();
      if (c.norm_optimal) it.cross_check_iterations = c.norm_optimal->iterations;
      it.cross_check_objective_difference = (law.check_objective() - law.objective()) /
                                            std::max(1e-300, std::abs(law.objective()));
      it.cross_check_backend = ToString(options.cross_check->backend);
      it.cross_check_status =
          c.norm_optimal ? ToString(c.norm_optimal->termination) : ToString(c.status);
      it.cross_check_time_s = c.time_s;
      it.cross_check_max_difference = law.max_difference();
    }
    it.s_weight = s_weight;
    const Eigen::VectorXd u_next = ToSupervector(t.input);
    CheckBounds(u_next, options.constraints, &it.constraint_violation, &it.active_bounds);
    for (Eigen::Index k = 0; k < n; ++k) {
      it.correction1_max_abs = std::max(it.correction1_max_abs, std::abs(u_next(2 * k)));
      it.correction2_max_abs = std::max(it.correction2_max_abs, std::abs(u_next(2 * k + 1)));
    }
    it.trust_ratio = predicted_decrease > 0.0
                         ? (cost(e_trust) - cost(trust_filter(t.error))) / predicted_decrease
                         : std::numeric_limits<double>::quiet_NaN();
    // NaN (no decrease predicted) counts as a failed step.
    const bool failed = !(it.trust_ratio >= options.trust_reject_below);
    it.rejected = trust && failed;
    if (trust && t.trial < options.iterations) {
      double next = s_weight;
      if (failed || it.trust_ratio < options.trust_shrink_below) {
        next = s_weight * options.trust_factor;
      } else if (it.trust_ratio > options.trust_expand_above) {
        next = std::max(options.s_weight, s_weight / options.trust_factor);
      }
      if (next != s_weight) {
        s_weight = next;
        law.Reweight(weights(s_weight));
      }
    }
    judged = std::move(it);
    return !judged.rejected;
  };
  hooks.on_trial = [&](const TrialRecord& t) {
    if (t.trial == 0) {
      judged = MeasureTrial(0, first, rho);
      judged.solve_time_s = setup.time_s;
      judged.solver_status = "setup";
    }
    out.iterations.push_back(judged);
    if (on_trial) on_trial(judged);
  };
  RunTrialLoop(law, robot_plant, loop, hooks);
  out.last = robot_plant.last_run();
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
  identification::DampedSinusoidOptions grid;  // 2.5 to 6 Hz by 0.01, damping 0.005 to 0.2
  grid.f_min_hz = 2.5;
  grid.f_max_hz = 6.0;
  grid.frequencies = 351;
  grid.damping_min = 0.005;
  grid.damping_max = 0.2;
  grid.dampings = 30;
  const identification::DampedSinusoidFit fit = identification::FitDampedSinusoid(t, y, grid);
  return Eigen::Vector2d(fit.frequency_hz, fit.damping);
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
  result.solver = options.norm_optimal.solver;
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
      ComparisonRun run;
      run.method = "paper";
      run.height_m = h;
      // Every method's trials are measured by MeasureTrial from their runs.
      so.on_run = [&](const RobotStudyIteration& s, const robot::SimulationResult& trial) {
        ComparisonIteration it = MeasureTrial(s.iteration, trial, out.rho_m);
        it.correction1_max_abs = s.correction1_max_abs;
        it.correction2_max_abs = s.correction2_max_abs;
        it.solver_status = "serial";
        run.iterations.push_back(it);
        cb(it);
      };
      const auto t0 = std::chrono::steady_clock::now();
      const RobotStudyResult study = RunRobotStudy(plant, so);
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
      if (no.solver.backend == NormOptimalBackend::kIpopt ||
          no.solver.backend == NormOptimalBackend::kInteriorPoint) {
        no.solver.backend = NormOptimalBackend::kRiccati;
      }
      unconstrained = RunNormOptimalRobotIlc(plant, p.reference, sim, p.model, p.first, no,
                                             report("norm_optimal", h));
      unconstrained.height_m = h;
    }
    if (options.run_constrained) {
      // Bounds: fractions of the unconstrained law's extremes.
      NormOptimalRobotOptions co = options.norm_optimal;
      co.iterations = options.iterations;
      // Ipopt relaxes the bounds by 1e-8 by default; both solvers keep them exactly.
      co.solver.ipopt_options.emplace("bound_relax_factor", "0");
      co.solver.backend = options.constrained_backend;
      if (options.constrained_cross_check) {
        co.cross_check = co.solver;
        co.cross_check->backend = options.constrained_backend == NormOptimalBackend::kIpopt
                                      ? NormOptimalBackend::kInteriorPoint
                                      : NormOptimalBackend::kIpopt;
      }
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
                  {"constrained_backend", ToString(options.constrained_backend)},
                  {"constrained_cross_check", options.constrained_cross_check},
                  {"solver", SolverOptionsJson(result.solver)},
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
        if (!it.cross_check_backend.empty()) {
          its.back()["solver_iterations"] = it.solver_iterations;
          its.back()["cross_check"] = {{"backend", it.cross_check_backend},
                                       {"status", it.cross_check_status},
                                       {"iterations", it.cross_check_iterations},
                                       {"objective_difference",
                                        Finite(it.cross_check_objective_difference)},
                                       {"solve_time_s", Finite(it.cross_check_time_s)},
                                       {"max_correction_difference",
                                        Finite(it.cross_check_max_difference)}};
        }
      }
      methods[r.method] = {{"iterations", its}, {"wall_time_s", r.wall_time_s}};
    }
    hj["methods"] = methods;
    heights.push_back(hj);

    // The comparison's targets at this height.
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
    // The constrained law's two solvers, trial by trial.
    for (const ComparisonRun& r : h.runs) {
      if (r.iterations.size() < 2 || r.iterations[1].cross_check_backend.empty()) continue;
      const std::string primary = r.iterations[1].solver_backend;
      const std::string check = r.iterations[1].cross_check_backend;
      s << "  " << r.method << " law, both solvers per update: time s (iterations) of "
        << primary << " (applied) and " << check
        << ", largest |correction difference| (motor rad), objective difference (relative)\n";
      s << "  iter" << std::setw(17) << primary << std::setw(17) << check << std::setw(12)
        << "max diff" << std::setw(12) << "objective\n";
      double worst = 0.0, worst_objective = 0.0, total = 0.0, total_check = 0.0;
      auto cell = [](double time, int iterations) {
        std::ostringstream c;
        c << std::fixed << std::setprecision(3) << time << " (" << iterations << ")";
        return c.str();
      };
      for (std::size_t k = 1; k < r.iterations.size(); ++k) {
        const ComparisonIteration& it = r.iterations[k];
        s << "  " << std::setw(4) << it.iteration << std::setw(17)
          << cell(it.solve_time_s, it.solver_iterations) << std::setw(17)
          << cell(it.cross_check_time_s, it.cross_check_iterations) << std::scientific
          << std::setprecision(2) << std::setw(12) << it.cross_check_max_difference
          << std::setw(12) << it.cross_check_objective_difference << std::fixed
          << std::setprecision(3) << "\n";
        worst = std::max(worst, it.cross_check_max_difference);
        worst_objective = std::max(worst_objective, std::abs(it.cross_check_objective_difference));
        total += it.solve_time_s;
        total_check += it.cross_check_time_s;
      }
      s << "  total" << std::setw(16) << cell(total, 0).substr(0, cell(total, 0).find(' '))
        << std::setw(17) << cell(total_check, 0).substr(0, cell(total_check, 0).find(' '))
        << std::scientific << std::setprecision(2) << std::setw(12) << worst << std::setw(12)
        << worst_objective << std::fixed << std::setprecision(3) << "\n";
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
