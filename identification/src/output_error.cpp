#include "ilc/identification/output_error.h"

#include <ceres/ceres.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <nlopt.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include "ceres_parameters.h"
#include "ilc/core/errors.h"
#include "model_dispatch.h"
#include "model_traits.h"

namespace ilc::identification {

using ::ilc::internal::Concat;

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// rho applied per residual through r' = sign(r) sqrt(rho(r^2)): Ceres applies
// a LossFunction to a whole residual block (a shooting interval), but an
// outlier is one sample. rho as ceres::HuberLoss / ceres::CauchyLoss.
template <typename T>
T RobustTransform(const T& r, RobustLoss loss, double a) {
  using std::abs;
  using std::log;
  using std::sqrt;
  switch (loss) {
    case RobustLoss::kNone:
      return r;
    case RobustLoss::kHuber: {
      if (abs(r) <= T(a)) return r;
      const T v = sqrt(2.0 * a * abs(r) - a * a);
      return r < T(0.0) ? T(-v) : v;
    }
    case RobustLoss::kCauchy: {
      if (abs(r) < T(1e-4 * a)) return r;  // sqrt(log(1 + t^2)) ~ |t| near 0
      const T v = a * sqrt(log(1.0 + (r * r) / (a * a)));
      return r < T(0.0) ? T(-v) : v;
    }
  }
  return r;
}

// Sizes and weights shared by every interval of one problem.
template <typename Model>
struct Weights {
  static constexpr int P = Model::kParameters, S = Model::kStates, O = Model::kOutputs;
  std::array<double, P> pscale{};      // p = z * pscale
  std::array<double, S> xscale{};      // x = s * xscale (node variables)
  std::array<double, S> xnoise{};      // continuity residual scale
  std::array<double, O> inv_sigma{};   // output whitening
  double continuity_weight = 1.0;
  RobustLoss loss = RobustLoss::kNone;
  double loss_scale = 3.0;
  double Ts = 0.0;
  int substeps = 1;
  InputHold hold = InputHold::kZeroOrder;
};

// One shooting interval: outputs at samples begin .. begin+count-1 simulated
// from the node state, and (when a next node exists) the continuity residual.
template <typename Model>
class IntervalCost {
 public:
  static constexpr int P = Model::kParameters, S = Model::kStates, O = Model::kOutputs;

  IntervalCost(const Model& model, const Weights<Model>* w, const DriveData& data,
               Eigen::Index begin, Eigen::Index count, bool has_next)
      : model_(model), w_(w), count_(count), has_next_(has_next) {
    const Eigen::Index steps = count + (has_next ? 1 : 0);
    u_.resize(static_cast<std::size_t>(steps));
    for (Eigen::Index i = 0; i < steps; ++i) {
      u_[static_cast<std::size_t>(i)] = internal::InputAt(model, data, begin + i);
    }
    y_.resize(static_cast<std::size_t>(count * O));
    for (Eigen::Index i = 0; i < count; ++i) {
      for (int c = 0; c < O; ++c) y_[static_cast<std::size_t>(i * O + c)] = data.outputs(begin + i, c);
    }
  }

  int num_residuals() const { return static_cast<int>(count_ * O + (has_next_ ? S : 0)); }

  template <typename T>
  bool operator()(const T* z, const T* s, const T* s_next, T* r) const {
    return Evaluate(z, s, s_next, r);
  }
  template <typename T>
  bool operator()(const T* z, const T* s, T* r) const {
    return Evaluate(z, s, static_cast<const T*>(nullptr), r);
  }

  /// Outputs of the interval (count x O) for double parameters in units.
  void Predict(const double* p, const double* x0, Eigen::Ref<Eigen::MatrixXd> y) const {
    Eigen::Matrix<double, S, 1> x = Eigen::Map<const Eigen::Matrix<double, S, 1>>(x0);
    std::array<double, O> yk{};
    for (Eigen::Index i = 0; i < count_; ++i) {
      model_.Output(p, x.data(), yk.data());
      for (int c = 0; c < O; ++c) y(i, c) = yk[static_cast<std::size_t>(c)];
      if (i + 1 < count_) Step(p, i, &x);
    }
  }

 private:
  template <typename T>
  void Step(const T* p, Eigen::Index i, Eigen::Matrix<T, S, 1>* x) const {
    const std::size_t k = static_cast<std::size_t>(i);
    IntegrateSample(model_, p, u_[k], u_[k + 1 < u_.size() ? k + 1 : k], w_->Ts, w_->substeps,
                    w_->hold, x);
  }

  template <typename T>
  bool Evaluate(const T* z, const T* s, const T* s_next, T* r) const {
    std::array<T, P> p;
    for (int j = 0; j < P; ++j) p[static_cast<std::size_t>(j)] = z[j] * w_->pscale[static_cast<std::size_t>(j)];
    Eigen::Matrix<T, S, 1> x;
    for (int j = 0; j < S; ++j) x[j] = s[j] * w_->xscale[static_cast<std::size_t>(j)];
    std::array<T, O> yk;
    for (Eigen::Index i = 0; i < count_; ++i) {
      model_.Output(p.data(), x.data(), yk.data());
      for (int c = 0; c < O; ++c) {
        const std::size_t q = static_cast<std::size_t>(i * O + c);
        const T e = (yk[static_cast<std::size_t>(c)] - y_[q]) * w_->inv_sigma[static_cast<std::size_t>(c)];
        r[q] = RobustTransform(e, w_->loss, w_->loss_scale);
      }
      if (i + 1 < count_ || has_next_) Step(p.data(), i, &x);
    }
    if (has_next_) {
      T* rc = r + count_ * O;
      for (int j = 0; j < S; ++j) {
        const std::size_t jj = static_cast<std::size_t>(j);
        rc[j] = w_->continuity_weight * (x[j] - s_next[j] * w_->xscale[jj]) / w_->xnoise[jj];
      }
    }
    return true;
  }

  Model model_;
  const Weights<Model>* w_;
  Eigen::Index count_;
  bool has_next_;
  std::vector<typename Model::Input> u_;
  std::vector<double> y_;
};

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

class ProgressCallback : public ceres::IterationCallback {
 public:
  explicit ProgressCallback(const std::function<void(const std::string&)>& f) : f_(f) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    f_(Concat("iteration ", s.iteration, ": cost ", s.cost, ", change ", s.cost_change,
              ", |gradient| ", s.gradient_max_norm, ", step ", s.step_norm));
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const std::function<void(const std::string&)>& f_;
};

// The whole output-error problem for one model type.
template <typename Model>
class Problem {
 public:
  static constexpr int P = Model::kParameters, S = Model::kStates, O = Model::kOutputs;
  using StateVec = Eigen::Matrix<double, S, 1>;

  Problem(const Model& model, const ParameterSet& set, const std::vector<DriveData>& data,
          const OutputErrorOptions& options, const std::vector<double>& sigma,
          const Eigen::VectorXd& p0, int shooting_interval)
      : model_(model), set_(set), data_(data), options_(options), K_(shooting_interval) {
    const Eigen::VectorXd ps = set.Scales();
    for (int j = 0; j < P; ++j) w_.pscale[static_cast<std::size_t>(j)] = ps[j];
    for (int c = 0; c < O; ++c) w_.inv_sigma[static_cast<std::size_t>(c)] = 1.0 / sigma[static_cast<std::size_t>(c)];
    w_.continuity_weight = options.continuity_weight;
    w_.loss = options.loss;
    w_.loss_scale = options.loss_scale;
    w_.Ts = data.front().sample_time;
    w_.substeps = options.substeps;
    w_.hold = options.input_hold;
    internal::StateNoise(model, p0.data(), sigma.data(), w_.Ts, w_.xnoise.data());
    z_.resize(P);
    for (int j = 0; j < P; ++j) z_[j] = p0[j] / ps[j];
    // Node variables scaled by the largest magnitude each state takes.
    std::array<double, S> mag{};
    for (const DriveData& d : data) {
      nodes_.push_back(InitialNodeStates(p0, d));
      for (int j = 0; j < S; ++j) {
        mag[static_cast<std::size_t>(j)] = std::max(mag[static_cast<std::size_t>(j)], nodes_.back().col(j).cwiseAbs().maxCoeff());
      }
    }
    for (int j = 0; j < S; ++j) {
      const std::size_t jj = static_cast<std::size_t>(j);
      w_.xscale[jj] = std::max({mag[jj], w_.xnoise[jj], 1e-300});
    }
    for (auto& nd : nodes_) {
      for (int j = 0; j < S; ++j) nd.col(j) /= w_.xscale[static_cast<std::size_t>(j)];
    }
    // Row-major copies so that each node is a contiguous parameter block.
    for (auto& nd : nodes_) node_storage_.emplace_back(nd.transpose());
    for (std::size_t e = 0; e < data.size(); ++e) {
      const auto nodes = ShootingNodes(data[e].samples(), K_);
      std::vector<IntervalCost<Model>> iv;
      for (std::size_t i = 0; i < nodes.size(); ++i) {
        const bool has_next = i + 1 < nodes.size();
        const Eigen::Index end = has_next ? nodes[i + 1] : data[e].samples();
        iv.emplace_back(model, &w_, data[e], nodes[i], end - nodes[i], has_next);
      }
      intervals_.push_back(std::move(iv));
      node_samples_.push_back(nodes);
    }
  }

  // The intervals point at w_: never copied or moved.
  Problem(const Problem&) = delete;
  Problem& operator=(const Problem&) = delete;

  Eigen::MatrixXd InitialNodeStates(const Eigen::VectorXd& p, const DriveData& d) const {
    const auto nodes = ShootingNodes(d.samples(), K_);
    const Eigen::MatrixXd v = SmoothedDerivative(d.outputs, d.sample_time);
    Eigen::MatrixXd out(static_cast<Eigen::Index>(nodes.size()), S);
    // Every data column (TwoMassMotorEquation reads the load position too).
    Eigen::VectorXd y(d.outputs.cols()), yd(d.outputs.cols());
    StateVec x;
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      y = d.outputs.row(nodes[i]).transpose();
      yd = v.row(nodes[i]).transpose();
      internal::StateFromOutputs(model_, p.data(), y.data(), yd.data(), x.data());
      out.row(static_cast<Eigen::Index>(i)) = x.transpose();
    }
    return out;
  }

  double* node(std::size_t e, std::size_t i) {
    return node_storage_[e].data() + static_cast<Eigen::Index>(i) * S;
  }
  double* z() { return z_.data(); }

  Eigen::VectorXd Parameters() const { return z_.cwiseProduct(Scales()); }
  Eigen::VectorXd Scales() const {
    Eigen::VectorXd s(P);
    for (int j = 0; j < P; ++j) s[j] = w_.pscale[static_cast<std::size_t>(j)];
    return s;
  }
  void SetParameters(const Eigen::VectorXd& p) { z_ = p.cwiseQuotient(Scales()); }
  Eigen::VectorXd NodeScales() const {
    Eigen::VectorXd s(S);
    for (int j = 0; j < S; ++j) s[j] = w_.xscale[static_cast<std::size_t>(j)];
    return s;
  }

  /// Nodes of experiment e in units (nodes x S).
  Eigen::MatrixXd Nodes(std::size_t e) const {
    Eigen::MatrixXd m = node_storage_[e].transpose();
    for (int j = 0; j < S; ++j) m.col(j) *= w_.xscale[static_cast<std::size_t>(j)];
    return m;
  }
  void SetNodes(std::size_t e, const Eigen::Ref<const Eigen::MatrixXd>& nodes) {
    ILC_CHECK_ARGUMENT(nodes.rows() == static_cast<Eigen::Index>(node_samples_[e].size()) &&
                           nodes.cols() == S,
                       "expected ", node_samples_[e].size(), " x ", S, " node states, got ",
                       nodes.rows(), " x ", nodes.cols());
    Eigen::MatrixXd m = nodes;
    for (int j = 0; j < S; ++j) m.col(j) /= w_.xscale[static_cast<std::size_t>(j)];
    node_storage_[e] = m.transpose();
  }

  /// Adds every residual block; parameters constant when `hold_parameters`.
  void Build(ceres::Problem* problem, bool hold_parameters) {
    if (hold_parameters) {
      problem->AddParameterBlock(z_.data(), P);
      problem->SetParameterBlockConstant(z_.data());
    } else {
      internal::AddParameterBlock(set_, Scales(), z_.data(), problem);
    }
    for (std::size_t e = 0; e < intervals_.size(); ++e) {
      auto& iv = intervals_[e];
      for (std::size_t i = 0; i < iv.size(); ++i) {
        const bool has_next = i + 1 < iv.size();
        using F = IntervalCost<Model>;
        auto* functor = new F(iv[i]);
        const int nr = functor->num_residuals();
        if (has_next) {
          auto* cost = new ceres::AutoDiffCostFunction<F, ceres::DYNAMIC, P, S, S>(functor, nr);
          problem->AddResidualBlock(cost, nullptr, z_.data(), node(e, i), node(e, i + 1));
        } else {
          auto* cost = new ceres::AutoDiffCostFunction<F, ceres::DYNAMIC, P, S>(functor, nr);
          problem->AddResidualBlock(cost, nullptr, z_.data(), node(e, i));
        }
      }
    }
  }

  /// Multiple-shooting prediction of experiment e (n x O).
  Eigen::MatrixXd Predict(std::size_t e) const {
    const Eigen::VectorXd p = Parameters();
    const Eigen::MatrixXd nodes = Nodes(e);
    Eigen::MatrixXd y(data_[e].samples(), O);
    const auto& ns = node_samples_[e];
    for (std::size_t i = 0; i < ns.size(); ++i) {
      const Eigen::Index end = i + 1 < ns.size() ? ns[i + 1] : data_[e].samples();
      const StateVec x0 = nodes.row(static_cast<Eigen::Index>(i)).transpose();
      intervals_[e][i].Predict(p.data(), x0.data(), y.middleRows(ns[i], end - ns[i]));
    }
    return y;
  }

  /// Free run of experiment e from its first node (n x O).
  Eigen::MatrixXd Simulate(std::size_t e) const {
    const Eigen::VectorXd p = Parameters();
    const StateVec x0 = Nodes(e).row(0).transpose();
    const DriveData& d = data_[e];
    Eigen::MatrixXd y(d.samples(), O);
    StateVec x = x0;
    std::array<double, O> yk{};
    for (Eigen::Index k = 0; k < d.samples(); ++k) {
      model_.Output(p.data(), x.data(), yk.data());
      for (int c = 0; c < O; ++c) y(k, c) = yk[static_cast<std::size_t>(c)];
      if (k + 1 < d.samples()) {
        IntegrateSample(model_, p.data(), internal::InputAt(model_, d, k),
                        internal::InputAt(model_, d, k + 1), d.sample_time, options_.substeps,
                        options_.input_hold, &x);
        if (!x.allFinite()) {
          y.bottomRows(d.samples() - k - 1).setConstant(std::numeric_limits<double>::quiet_NaN());
          break;
        }
      }
    }
    return y;
  }

  /// Sum of squared whitened output residuals with the nodes held at the
  /// data-derived states for parameters p (global stage).
  double DataNodeCost(const Eigen::VectorXd& p) const {
    double cost = 0.0;
    Eigen::MatrixXd y;
    for (std::size_t e = 0; e < data_.size(); ++e) {
      const Eigen::MatrixXd nodes = InitialNodeStates(p, data_[e]);
      const auto& ns = node_samples_[e];
      for (std::size_t i = 0; i < ns.size(); ++i) {
        const Eigen::Index end = i + 1 < ns.size() ? ns[i + 1] : data_[e].samples();
        y.resize(end - ns[i], O);
        const StateVec x0 = nodes.row(static_cast<Eigen::Index>(i)).transpose();
        intervals_[e][i].Predict(p.data(), x0.data(), y);
        for (int c = 0; c < O; ++c) {
          const double r = ((y.col(c) - data_[e].outputs.col(c).segment(ns[i], end - ns[i])) *
                            w_.inv_sigma[static_cast<std::size_t>(c)])
                               .squaredNorm();
          cost += std::isfinite(r) ? r : 1e300;
        }
      }
    }
    return std::min(cost, 1e300);
  }

  int num_nodes_total() const {
    int n = 0;
    for (const auto& ns : node_samples_) n += static_cast<int>(ns.size());
    return n;
  }

  double deflection_factor() const {
    const Eigen::VectorXd p = Parameters();
    return internal::DeflectionFactor(model_, p.data());
  }

  /// Where each residual row of the interval blocks comes from, in the
  /// order of Build: experiment, sample and output channel, or sample -1
  /// for a continuity row.
  struct RowOrigin {
    std::size_t experiment = 0;
    Eigen::Index sample = -1;
    int channel = 0;
  };
  std::vector<RowOrigin> RowOrigins() const {
    std::vector<RowOrigin> rows;
    for (std::size_t e = 0; e < intervals_.size(); ++e) {
      for (std::size_t i = 0; i < intervals_[e].size(); ++i) {
        const int nr = intervals_[e][i].num_residuals();
        const int outputs = nr - (i + 1 < intervals_[e].size() ? S : 0);
        for (int q = 0; q < nr; ++q) {
          if (q < outputs) rows.push_back({e, node_samples_[e][i] + q / O, q % O});
          else rows.push_back({e, -1, 0});
        }
      }
    }
    return rows;
  }

  /// The parameter block and every node block, in the order of the
  /// variables x = (z, nodes of experiment 0, 1, ...).
  std::vector<double*> VariableBlocks() {
    std::vector<double*> blocks{z_.data()};
    for (std::size_t e = 0; e < node_samples_.size(); ++e) {
      for (std::size_t i = 0; i < node_samples_[e].size(); ++i) blocks.push_back(node(e, i));
    }
    return blocks;
  }

 private:
  Model model_;
  const ParameterSet& set_;
  const std::vector<DriveData>& data_;
  const OutputErrorOptions& options_;
  int K_;
  Weights<Model> w_;
  Eigen::VectorXd z_;
  std::vector<Eigen::MatrixXd> nodes_;
  std::vector<Eigen::Matrix<double, S, Eigen::Dynamic>> node_storage_;
  std::vector<std::vector<IntervalCost<Model>>> intervals_;
  std::vector<std::vector<Eigen::Index>> node_samples_;
};

ceres::Solver::Options SolverOptions(const OutputErrorOptions& o) {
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
  std::vector<ChannelFit> fit = ComputeFit(measured, model_out, names);
  if (f != 0.0 && measured.cols() >= 2) {
    const Eigen::VectorXd dm = measured.col(0) * f - measured.col(1);
    const Eigen::VectorXd ds = model_out.col(0) * f - model_out.col(1);
    ChannelFit d = ComputeFit(dm, ds, {"deflection"}).front();
    fit.push_back(d);
  }
  return fit;
}

// The model the options select: TwoMassMotorEquation for
// motor_equation_only (on two_mass), else the drive model itself.
template <typename F>
decltype(auto) VisitOutputErrorModel(const DriveModelOptions& model,
                                     const OutputErrorOptions& options, F&& f) {
  if (options.motor_equation_only) return f(internal::ConfiguredModel<TwoMassMotorEquation>(model));
  return internal::VisitDriveModel(model, std::forward<F>(f));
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
  ILC_CHECK_ARGUMENT(!options.motor_equation_only || model.kind == DriveKind::kTwoMass,
                     "motor_equation_only applies to the two_mass model");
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

// An autoregressive model of one residual channel from its sample
// autocovariance acov[0..]: Levinson-Durbin for the orders 0..max_order,
// the order by Akaike's criterion n ln(sigma_p^2) + 2 p, and the model's
// autocovariance gamma(l) (the sample values up to the order, then the AR
// recursion) out to the lag where |gamma| < 1e-3 gamma(0), at most max_lag.
// The fitted residuals of a model with free node states and parameters
// lose some of the noise's slow content, which a windowed sample
// autocovariance then misses (its long lags turn negative); the AR model's
// short lags are hardly touched and it extrapolates the slow decay.
std::vector<double> AutoregressiveAutocovariance(const std::vector<double>& acov, Eigen::Index n,
                                                 int max_order, int max_lag) {
  const double g0 = acov.front();
  if (!(g0 > 0.0)) return {0.0};
  max_order = std::min<int>(max_order, static_cast<int>(acov.size()) - 1);
  std::vector<double> phi, best_phi;
  double err = g0, best_aic = static_cast<double>(n) * std::log(g0);
  for (int p = 1; p <= max_order; ++p) {
    double k = acov[static_cast<std::size_t>(p)];
    for (int i = 1; i < p; ++i) k -= phi[static_cast<std::size_t>(i - 1)] * acov[static_cast<std::size_t>(p - i)];
    k /= err;
    std::vector<double> next(static_cast<std::size_t>(p));
    for (int i = 1; i < p; ++i) {
      next[static_cast<std::size_t>(i - 1)] =
          phi[static_cast<std::size_t>(i - 1)] - k * phi[static_cast<std::size_t>(p - i - 1)];
    }
    next[static_cast<std::size_t>(p - 1)] = k;
    phi = next;
    err *= 1.0 - k * k;
    if (!(err > 0.0)) break;
    const double aic = static_cast<double>(n) * std::log(err) + 2.0 * p;
    if (aic < best_aic) {
      best_aic = aic;
      best_phi = phi;
    }
  }
  const auto p = static_cast<int>(best_phi.size());
  std::vector<double> gamma(acov.begin(), acov.begin() + p + 1);
  for (int l = p + 1; l <= max_lag; ++l) {
    double g = 0.0;
    for (int i = 1; i <= p; ++i) g += best_phi[static_cast<std::size_t>(i - 1)] * gamma[static_cast<std::size_t>(l - i)];
    if (std::abs(g) < 1e-3 * g0) break;
    gamma.push_back(g);
  }
  return gamma;
}

// CovarianceModel::kColoredNoise of the file comment: the covariance of
// the scaled free parameters z (P x P, zero for fixed ones). `ceres_problem`
// is the one `problem` was built into. False if H is singular or the
// residuals cannot be evaluated.
template <typename Model>
bool ColoredNoiseCovariance(Problem<Model>& problem, ceres::Problem* ceres_problem,
                            const ParameterSet& set, const std::vector<DriveData>& experiments,
                            int bandwidth, Eigen::MatrixXd* cov_z, int* bandwidth_used) {
  constexpr int P = Model::kParameters, O = Model::kOutputs;
  // Residuals and Jacobian in Build's row order: the prior rows first (one
  // per free parameter with a prior), then the interval blocks. The
  // columns of z are its free parameters (the tangent space of its subset
  // manifold), then the node states.
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = problem.VariableBlocks();
  std::vector<double> residuals;
  ceres::CRSMatrix crs;
  if (!ceres_problem->Evaluate(eo, nullptr, &residuals, nullptr, &crs)) return false;
  const std::vector<int> free = set.FreeIndices();
  const auto pf = static_cast<Eigen::Index>(free.size());
  Eigen::Index priors = 0;
  for (int j : set.PriorIndices()) priors += set.at(j).fixed ? 0 : 1;
  const auto rows = static_cast<Eigen::Index>(residuals.size());
  const auto origin = problem.RowOrigins();
  if (priors + static_cast<Eigen::Index>(origin.size()) != rows || crs.num_cols < pf) return false;
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(crs.values.size());
  for (int row = 0; row < crs.num_rows; ++row) {
    for (int q = crs.rows[static_cast<std::size_t>(row)]; q < crs.rows[static_cast<std::size_t>(row) + 1]; ++q) {
      triplets.emplace_back(row, crs.cols[static_cast<std::size_t>(q)], crs.values[static_cast<std::size_t>(q)]);
    }
  }
  const Eigen::Index cols = crs.num_cols;
  Eigen::SparseMatrix<double> J(rows, cols);
  J.setFromTriplets(triplets.begin(), triplets.end());
  const Eigen::Map<const Eigen::VectorXd> r(residuals.data(), rows);
  const Eigen::SparseMatrix<double> H = Eigen::SparseMatrix<double>(J.transpose()) * J;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::MatrixXd X = ldlt.solve(Eigen::MatrixXd::Identity(cols, pf));  // H^-1 E_z
  if (ldlt.info() != Eigen::Success || !X.allFinite()) return false;
  const Eigen::MatrixXd M = J * X;  // d z / d (residual row), rows x pf

  // Per experiment and output channel: the influence rows (samples x pf)
  // and the output residuals (samples x O). Continuity and prior rows carry
  // no noise of the data.
  const std::size_t ne = experiments.size();
  std::vector<std::vector<Eigen::MatrixXd>> influence(ne);
  std::vector<Eigen::MatrixXd> residual(ne);
  for (std::size_t e = 0; e < ne; ++e) {
    influence[e].assign(O, Eigen::MatrixXd::Zero(experiments[e].samples(), pf));
    residual[e] = Eigen::MatrixXd::Zero(experiments[e].samples(), O);
  }
  for (Eigen::Index t = priors; t < rows; ++t) {
    const auto& o = origin[static_cast<std::size_t>(t - priors)];
    if (o.sample < 0) continue;
    influence[o.experiment][static_cast<std::size_t>(o.channel)].row(o.sample) = M.row(t);
    residual[o.experiment](o.sample, o.channel) = r[t];
  }
  // Pooled residual autocovariances: the channels' cross-covariance at lag
  // 0, each channel's autocovariance beyond it (the sample values up to a
  // given window, else its autoregressive model's; file comment).
  Eigen::Index n_total = 0, n_min = std::numeric_limits<Eigen::Index>::max();
  for (const DriveData& d : experiments) {
    n_total += d.samples();
    n_min = std::min(n_min, d.samples());
  }
  const int max_lag = static_cast<int>(std::max<Eigen::Index>(1, n_min / 4));
  constexpr int kMaxOrder = 20;
  const int sample_lags = std::min(bandwidth > 0 ? bandwidth : kMaxOrder, max_lag);
  std::vector<Eigen::MatrixXd> acov;
  for (int l = 0; l <= sample_lags; ++l) {
    Eigen::MatrixXd R = Eigen::MatrixXd::Zero(O, O);
    for (const Eigen::MatrixXd& E : residual) {
      const Eigen::Index n = E.rows();
      if (l < n) R += E.bottomRows(n - l).transpose() * E.topRows(n - l);
    }
    acov.push_back(R / static_cast<double>(n_total));
  }
  std::vector<std::vector<double>> channel(static_cast<std::size_t>(O));
  int L = 0;
  for (int c = 0; c < O; ++c) {
    std::vector<double> a;
    for (const Eigen::MatrixXd& R : acov) a.push_back(R(c, c));
    auto& g = channel[static_cast<std::size_t>(c)];
    g = bandwidth > 0 ? a : AutoregressiveAutocovariance(a, n_total, kMaxOrder, max_lag);
    L = std::max(L, static_cast<int>(g.size()) - 1);
  }
  // E[r_{k,c} r_{k-l,d}].
  auto R_at = [&](int l, int c, int d) {
    if (l == 0) return acov.front()(c, d);
    if (c != d) return 0.0;
    const auto& g = channel[static_cast<std::size_t>(c)];
    return l < static_cast<int>(g.size()) ? g[static_cast<std::size_t>(l)] : 0.0;
  };
  // Omega = sum_e sum_k sum_{|l| <= L} M_k^T R(l) M_{k-l}, rectangular window.
  Eigen::MatrixXd omega = Eigen::MatrixXd::Zero(pf, pf);
  for (const std::vector<Eigen::MatrixXd>& I : influence) {
    const Eigen::Index n = I.front().rows();
    for (int l = 0; l <= L && l < n; ++l) {
      Eigen::MatrixXd S = Eigen::MatrixXd::Zero(pf, pf);
      for (int c = 0; c < O; ++c) {
        for (int d = 0; d < O; ++d) {
          const double R = R_at(l, c, d);
          if (R == 0.0) continue;
          S += R * I[static_cast<std::size_t>(c)].bottomRows(n - l).transpose() *
               I[static_cast<std::size_t>(d)].topRows(n - l);
        }
      }
      omega += l == 0 ? S : Eigen::MatrixXd(S + S.transpose());
    }
  }
  // Prior rows: unit variance, independent of the data.
  for (Eigen::Index t = 0; t < priors; ++t) omega += M.row(t).transpose() * M.row(t);
  // The rectangular window can leave a slightly indefinite estimate; keep
  // the positive part.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(omega);
  if (eig.info() != Eigen::Success) return false;
  omega = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).asDiagonal() *
          eig.eigenvectors().transpose();
  cov_z->setZero(P, P);
  for (Eigen::Index i = 0; i < pf; ++i) {
    for (Eigen::Index j = 0; j < pf; ++j) {
      (*cov_z)(free[static_cast<std::size_t>(i)], free[static_cast<std::size_t>(j)]) = omega(i, j);
    }
  }
  *bandwidth_used = L;
  return cov_z->allFinite();
}

// NLopt global stage: updates p0 in place.
template <typename Model>
void RunGlobalStage(const Model& model, const ParameterSet& set,
                    const std::vector<DriveData>& experiments, const OutputErrorOptions& options,
                    const std::vector<double>& sigma, Eigen::VectorXd* p0, GlobalDetails* details) {
  const GlobalStartOptions& g = options.global;
  std::vector<int> idx;
  if (g.parameters.empty()) {
    for (int i : set.FreeIndices()) {
      if (std::isfinite(set.at(i).lower) && std::isfinite(set.at(i).upper)) idx.push_back(i);
    }
  } else {
    for (const std::string& name : g.parameters) {
      const ParameterSpec& s = set.at(std::string_view(name));
      ILC_CHECK_ARGUMENT(!s.fixed, "global stage: parameter '", name, "' is fixed");
      ILC_CHECK_ARGUMENT(std::isfinite(s.lower) && std::isfinite(s.upper), "global stage: parameter '",
                         name, "' needs finite lower and upper bounds, has [", s.lower, ", ",
                         s.upper, "]");
      idx.push_back(set.IndexOf(name));
    }
  }
  ILC_CHECK_ARGUMENT(!idx.empty(), "global stage: no free parameter with finite bounds to search");
  const nlopt_algorithm alg = nlopt_algorithm_from_string(g.algorithm.c_str());
  ILC_CHECK_ARGUMENT(static_cast<int>(alg) >= 0, "global stage: unknown NLopt algorithm '",
                     g.algorithm, "'");
  const int K = g.shooting_interval > 0 ? g.shooting_interval : options.shooting_interval;
  Problem<Model> problem(model, set, experiments, options, sigma, *p0, K);

  const unsigned n = static_cast<unsigned>(idx.size());
  std::vector<bool> logspace(n);
  std::vector<double> lb(n), ub(n), x(n);
  for (unsigned i = 0; i < n; ++i) {
    const ParameterSpec& s = set.at(idx[i]);
    logspace[i] = s.lower > 0.0;
    lb[i] = logspace[i] ? std::log(s.lower) : s.lower;
    ub[i] = logspace[i] ? std::log(s.upper) : s.upper;
    x[i] = logspace[i] ? std::log(s.initial) : s.initial;
  }
  struct Context {
    Problem<Model>* problem;
    Eigen::VectorXd p;
    const std::vector<int>* idx;
    const std::vector<bool>* logspace;
    int evaluations = 0;
  } ctx{&problem, *p0, &idx, &logspace};
  auto objective = [](unsigned m, const double* v, double*, void* data) -> double {
    auto* c = static_cast<Context*>(data);
    for (unsigned i = 0; i < m; ++i) {
      c->p[(*c->idx)[i]] = (*c->logspace)[i] ? std::exp(v[i]) : v[i];
    }
    ++c->evaluations;
    return c->problem->DataNodeCost(c->p);
  };
  details->run = true;
  details->algorithm = g.algorithm;
  details->initial_cost = problem.DataNodeCost(*p0);
  nlopt::opt opt(static_cast<nlopt::algorithm>(alg), n);
  opt.set_lower_bounds(lb);
  opt.set_upper_bounds(ub);
  opt.set_min_objective(objective, &ctx);
  opt.set_maxeval(g.max_evaluations);
  double best = details->initial_cost;
  std::vector<double> start = x;
  try {
    details->nlopt_result = static_cast<int>(opt.optimize(x, best));
  } catch (const std::exception& e) {
    details->nlopt_result = static_cast<int>(nlopt::FAILURE);
    x = start;
    best = details->initial_cost;
  }
  details->evaluations = ctx.evaluations;
  details->best_cost = best;
  details->best.resize(n);
  if (best <= details->initial_cost) {
    for (unsigned i = 0; i < n; ++i) {
      (*p0)[idx[i]] = logspace[i] ? std::exp(x[i]) : x[i];
    }
  }
  for (unsigned i = 0; i < n; ++i) {
    details->parameters.push_back(set.at(idx[i]).name);
    details->best[i] = (*p0)[idx[i]];
  }
}

template <typename Model>
OutputErrorSummary Estimate(const Model& model, const DriveModelOptions& model_options,
                            const ParameterSet& set, const std::vector<DriveData>& experiments,
                            const OutputErrorOptions& options) {
  constexpr int P = Model::kParameters, S = Model::kStates, O = Model::kOutputs;
  OutputErrorSummary summary;
  bool estimated = false;
  const std::vector<double> sigma = NoiseLevels(experiments, options, &estimated);
  summary.noise_std_used = sigma;
  Eigen::VectorXd p0 = set.InitialValues();

  if (options.global.enabled) {
    if (options.progress) options.progress("global stage (" + options.global.algorithm + ")");
    const auto t0 = Clock::now();
    RunGlobalStage(model, set, experiments, options, sigma, &p0, &summary.global);
    summary.global_time_s = Seconds(t0);
    if (options.progress) {
      options.progress(Concat("global stage: cost ", summary.global.initial_cost, " -> ",
                              summary.global.best_cost, " in ", summary.global.evaluations,
                              " evaluations"));
    }
  }

  Problem<Model> problem(model, set, experiments, options, sigma, p0, options.shooting_interval);
  ceres::Problem::Options problem_options;
  ceres::Problem ceres_problem(problem_options);
  problem.Build(&ceres_problem, false);

  ceres::Solver::Options solver_options = SolverOptions(options);
  ProgressCallback callback(options.progress);
  if (options.progress) solver_options.callbacks.push_back(&callback);
  ceres::Solver::Summary cs;
  const auto t0 = Clock::now();
  ceres::Solve(solver_options, &ceres_problem, &cs);
  summary.solve_time_s = Seconds(t0);

  summary.termination = FromCeres(cs.termination_type);
  summary.message = cs.message;
  summary.iterations = static_cast<int>(cs.iterations.size()) - 1;
  for (const ceres::IterationSummary& it : cs.iterations) {
    summary.iteration_records.push_back({it.iteration, it.cost, it.gradient_max_norm,
                                         it.step_norm, it.cumulative_time_in_seconds});
  }
  summary.ceres.brief_report = cs.BriefReport();
  summary.ceres.full_report = cs.FullReport();
  summary.ceres.termination_type = ceres::TerminationTypeToString(cs.termination_type);
  summary.ceres.successful_steps = cs.num_successful_steps;
  summary.ceres.unsuccessful_steps = cs.num_unsuccessful_steps;
  summary.ceres.initial_cost = cs.initial_cost;
  summary.ceres.final_cost = cs.final_cost;
  summary.ceres.num_residuals = cs.num_residuals;
  summary.ceres.num_parameters = cs.num_parameters;

  const Eigen::VectorXd p = problem.Parameters();
  const std::vector<std::string> names = FittedOutputNames(model_options, options);

  // Output residuals, fits, variance factor.
  double ssq = 0.0;
  Eigen::Index n_out = 0;
  std::vector<double> chan_ssq(O, 0.0);
  std::vector<Eigen::Index> chan_n(O, 0);
  for (std::size_t e = 0; e < experiments.size(); ++e) {
    ExperimentFit fit;
    fit.name = experiments[e].name;
    fit.predicted = problem.Predict(e);
    fit.simulated = problem.Simulate(e);
    const double f = problem.deflection_factor();
    const auto measured = experiments[e].outputs.leftCols(O);
    fit.prediction = FitWithDeflection(measured, fit.predicted, names, f);
    fit.simulation = FitWithDeflection(measured, fit.simulated, names, f);
    for (int c = 0; c < O; ++c) {
      const double s = (fit.predicted.col(c) - experiments[e].outputs.col(c)).squaredNorm();
      chan_ssq[static_cast<std::size_t>(c)] += s;
      chan_n[static_cast<std::size_t>(c)] += experiments[e].samples();
      ssq += s / (sigma[static_cast<std::size_t>(c)] * sigma[static_cast<std::size_t>(c)]);
      n_out += experiments[e].samples();
    }
    summary.fit.push_back(std::move(fit));
    summary.nodes.push_back(problem.Nodes(e));
  }
  for (int c = 0; c < O; ++c) {
    summary.residual_rms.push_back(std::sqrt(chan_ssq[static_cast<std::size_t>(c)] /
                                             static_cast<double>(chan_n[static_cast<std::size_t>(c)])));
  }
  const int n_free = static_cast<int>(set.FreeIndices().size());
  const Eigen::Index dof = n_out - n_free - static_cast<Eigen::Index>(problem.num_nodes_total()) * S;
  summary.variance_factor = estimated && dof > 0 ? ssq / static_cast<double>(dof) : 1.0;

  // Estimates and covariance.
  EstimatedParameters& r = summary.result;
  r.estimates = p;
  r.std = Eigen::VectorXd::Zero(P);
  if (options.compute_covariance && n_free > 0 && summary.termination != Termination::kFailure) {
    const auto tc = Clock::now();
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::SPARSE_QR;
    co.num_threads = options.num_threads;
    ceres::Covariance covariance(co);
    std::vector<std::pair<const double*, const double*>> blocks{{problem.z(), problem.z()}};
    if (covariance.Compute(blocks, &ceres_problem)) {
      Eigen::Matrix<double, P, P, Eigen::RowMajor> cz;
      covariance.GetCovarianceBlock(problem.z(), problem.z(), cz.data());
      const Eigen::VectorXd s = problem.Scales();
      r.covariance = summary.variance_factor * (s.asDiagonal() * cz * s.asDiagonal());
      r.covariance_ok = r.covariance.allFinite();
    } else {
      summary.ceres.covariance_message =
          "covariance not computed: the Jacobian is rank deficient (some free parameters are "
          "not identifiable from these data; fix them or add priors)";
    }
    summary.covariance_time_s = Seconds(tc);
  }
  if (r.covariance_ok && options.covariance_model == CovarianceModel::kColoredNoise) {
    const auto tc = Clock::now();
    summary.white_noise_std = r.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
    Eigen::MatrixXd cz;
    if (ColoredNoiseCovariance(problem, &ceres_problem, set, experiments, options.covariance_bandwidth, &cz,
                               &summary.covariance_bandwidth_used)) {
      const Eigen::VectorXd s = problem.Scales();
      r.covariance = s.asDiagonal() * cz * s.asDiagonal();
    } else {
      r.covariance_ok = false;
      summary.ceres.covariance_message =
          "coloured-noise covariance not computed: the residual Jacobian could not be evaluated "
          "or J^T J is singular";
    }
    summary.covariance_time_s += Seconds(tc);
  }
  if (r.covariance_ok) {
    r.std = r.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
    r.correlation = Eigen::MatrixXd::Zero(P, P);
    for (int i = 0; i < P; ++i) {
      for (int j = 0; j < P; ++j) {
        if (r.std[i] > 0.0 && r.std[j] > 0.0) {
          r.correlation(i, j) = r.covariance(i, j) / (r.std[i] * r.std[j]);
        }
      }
    }
  } else if (options.compute_covariance) {
    for (int i : set.FreeIndices()) r.std[i] = std::numeric_limits<double>::quiet_NaN();
  }
  for (int i = 0; i < P; ++i) {
    const ParameterSpec& s = set.at(i);
    ParameterEstimate pe;
    pe.name = s.name;
    pe.unit = s.unit;
    pe.estimate = p[i];
    pe.std = r.std[i];
    pe.fixed = s.fixed;
    const double tol = 1e-9 * std::max(std::abs(p[i]), s.EffectiveScale());
    pe.at_bound = !s.fixed && (std::abs(p[i] - s.lower) <= tol || std::abs(p[i] - s.upper) <= tol);
    r.parameters.push_back(pe);
  }
  return summary;
}

}  // namespace

bool OutputErrorOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (shooting_interval < 2) return fail(Concat("shooting_interval must be >= 2, got ", shooting_interval));
  if (!(continuity_weight > 0.0) || !std::isfinite(continuity_weight)) {
    return fail(Concat("continuity_weight must be finite and > 0, got ", continuity_weight));
  }
  if (substeps < 1) return fail(Concat("substeps must be >= 1, got ", substeps));
  for (std::size_t c = 0; c < output_noise_std.size(); ++c) {
    if (!(output_noise_std[c] > 0.0) || !std::isfinite(output_noise_std[c])) {
      return fail(Concat("output_noise_std[", c, "] must be finite and > 0, got ",
                         output_noise_std[c]));
    }
  }
  if (!(loss_scale > 0.0) || !std::isfinite(loss_scale)) {
    return fail(Concat("loss_scale must be finite and > 0, got ", loss_scale));
  }
  if (max_iterations < 0) return fail(Concat("max_iterations must be >= 0, got ", max_iterations));
  if (covariance_bandwidth < 0) {
    return fail(Concat("covariance_bandwidth must be >= 0 samples, got ", covariance_bandwidth));
  }
  if (num_threads < 1) return fail(Concat("num_threads must be >= 1, got ", num_threads));
  if (global.enabled) {
    if (global.max_evaluations < 1) {
      return fail(Concat("global.max_evaluations must be >= 1, got ", global.max_evaluations));
    }
    if (global.shooting_interval != 0 && global.shooting_interval < 2) {
      return fail(Concat("global.shooting_interval must be 0 or >= 2, got ",
                         global.shooting_interval));
    }
    if (static_cast<int>(nlopt_algorithm_from_string(global.algorithm.c_str())) < 0) {
      return fail(Concat("global.algorithm '", global.algorithm,
                         "' is not an NLopt algorithm name (e.g. GN_DIRECT_L)"));
    }
  }
  return true;
}

std::string OutputErrorSummary::BriefReport() const {
  std::ostringstream os;
  os << "output error: " << ToString(termination) << " after " << iterations << " iterations, cost "
     << ceres.initial_cost << " -> " << ceres.final_cost << ", " << solve_time_s << " s";
  for (const ExperimentFit& f : fit) {
    os << "; " << (f.name.empty() ? std::string("data") : f.name) << " NRMSE";
    for (const ChannelFit& c : f.prediction) os << " " << c.channel << " " << c.nrmse;
  }
  return os.str();
}

std::string OutputErrorSummary::FullReport() const {
  std::ostringstream os;
  os << BriefReport() << "\n" << message << "\n";
  if (global.run) {
    os << "global stage (" << global.algorithm << "): cost " << global.initial_cost << " -> "
       << global.best_cost << " in " << global.evaluations << " evaluations, "
       << global_time_s << " s\n";
  }
  os << "parameters (variance factor " << variance_factor << "):\n" << result.Table();
  if (!ceres.covariance_message.empty()) os << ceres.covariance_message << "\n";
  for (const ExperimentFit& f : fit) {
    os << "fit " << f.name << ":\n";
    for (std::size_t i = 0; i < f.prediction.size(); ++i) {
      os << "  " << f.prediction[i].channel << ": prediction NRMSE " << f.prediction[i].nrmse
         << ", relative error " << f.prediction[i].relative_error_percent
         << " %; free-run NRMSE " << f.simulation[i].nrmse << "\n";
    }
  }
  os << ceres.full_report;
  return os.str();
}

std::vector<Eigen::Index> ShootingNodes(Eigen::Index samples, int shooting_interval) {
  ILC_CHECK_ARGUMENT(shooting_interval >= 1, "shooting_interval must be >= 1, got ",
                     shooting_interval);
  std::vector<Eigen::Index> nodes;
  for (Eigen::Index k = 0; k < samples; k += shooting_interval) nodes.push_back(k);
  // A last interval of a single sample has nothing to fit: merge it.
  if (nodes.size() >= 2 && samples - nodes.back() < 2) nodes.pop_back();
  return nodes;
}

std::vector<double> EstimateNoiseStd(const Eigen::Ref<const Eigen::MatrixXd>& outputs) {
  const Eigen::Index n = outputs.rows();
  ILC_CHECK_ARGUMENT(n >= 3, "EstimateNoiseStd needs at least 3 samples, got ", n);
  std::vector<double> out;
  for (Eigen::Index c = 0; c < outputs.cols(); ++c) {
    const auto y = outputs.col(c);
    const Eigen::VectorXd d2 = y.segment(2, n - 2) - 2.0 * y.segment(1, n - 2) + y.head(n - 2);
    const double s = std::sqrt(d2.squaredNorm() / (6.0 * static_cast<double>(n - 2)));
    const double range = y.maxCoeff() - y.minCoeff();
    out.push_back(std::max({s, 1e-9 * range, 1e-300}));
  }
  return out;
}

OutputErrorSummary EstimateOutputError(const DriveModelOptions& model,
                                       const ParameterSet& given,
                                       const std::vector<DriveData>& experiments,
                                       const OutputErrorOptions& options) {
  CheckInputs(model, given, experiments, options);
  // The motor equation alone does not see the load's parameters: held.
  ParameterSet parameters = given;
  if (options.motor_equation_only) {
    for (int j : {TwoMassDrive::kJl, TwoMassDrive::kDl, TwoMassDrive::kFlc, TwoMassDrive::kTaul})
      parameters.at(j).fixed = true;
  }
  return VisitOutputErrorModel(model, options, [&](const auto& m) {
    return Estimate(m, model, parameters, experiments, options);
  });
}

ExperimentFit ValidateOutputError(const DriveModelOptions& model, const ParameterSet& parameters,
                                  const DriveData& experiment, const OutputErrorOptions& options) {
  const std::vector<DriveData> experiments{experiment};
  CheckInputs(model, parameters, experiments, options);
  return VisitOutputErrorModel(model, options, [&](const auto& m) {
    using Model = std::remove_cvref_t<decltype(m)>;
    bool estimated = false;
    const std::vector<double> sigma = NoiseLevels(experiments, options, &estimated);
    Problem<Model> problem(m, parameters, experiments, options, sigma, parameters.InitialValues(),
                           options.shooting_interval);
    ceres::Problem ceres_problem;
    problem.Build(&ceres_problem, true);
    ceres::Solver::Summary cs;
    ceres::Solve(SolverOptions(options), &ceres_problem, &cs);
    ExperimentFit fit;
    fit.name = experiment.name;
    fit.predicted = problem.Predict(0);
    fit.simulated = problem.Simulate(0);
    const std::vector<std::string> names = FittedOutputNames(model, options);
    const auto measured = experiment.outputs.leftCols(Model::kOutputs);
    fit.prediction = FitWithDeflection(measured, fit.predicted, names, problem.deflection_factor());
    fit.simulation = FitWithDeflection(measured, fit.simulated, names, problem.deflection_factor());
    return fit;
  });
}

Eigen::MatrixXd InitialNodeStates(const DriveModelOptions& model,
                                  const Eigen::Ref<const Eigen::VectorXd>& parameters,
                                  const DriveData& experiment, int shooting_interval) {
  OutputErrorOptions options;
  options.shooting_interval = shooting_interval;
  return InitialNodeStates(model, parameters, experiment, options);
}

Eigen::MatrixXd InitialNodeStates(const DriveModelOptions& model,
                                  const Eigen::Ref<const Eigen::VectorXd>& parameters,
                                  const DriveData& experiment, const OutputErrorOptions& options) {
  ParameterSet set = DefaultParameters(model);
  ILC_CHECK_ARGUMENT(parameters.size() == set.size(), "expected ", set.size(),
                     " parameters, got ", parameters.size());
  const std::vector<DriveData> experiments{experiment};
  ValidateDriveData(experiment, NumOutputs(model.kind), 3);
  return VisitOutputErrorModel(model, options, [&](const auto& m) {
    using Model = std::remove_cvref_t<decltype(m)>;
    const std::vector<double> sigma(Model::kOutputs, 1.0);
    const Eigen::VectorXd p = parameters;
    Problem<Model> problem(m, set, experiments, options, sigma, p, options.shooting_interval);
    return problem.InitialNodeStates(p, experiment);
  });
}

Eigen::VectorXd OutputErrorResiduals(const DriveModelOptions& model,
                                     const Eigen::Ref<const Eigen::VectorXd>& parameters,
                                     const Eigen::Ref<const Eigen::MatrixXd>& nodes,
                                     const DriveData& experiment,
                                     const std::vector<double>& noise_std,
                                     const OutputErrorOptions& options,
                                     Eigen::MatrixXd* jacobian) {
  const ParameterSet set = DefaultParameters(model);
  ILC_CHECK_ARGUMENT(parameters.size() == set.size(), "expected ", set.size(),
                     " parameters, got ", parameters.size());
  const auto fitted = FittedOutputNames(model, options).size();
  ILC_CHECK_ARGUMENT(noise_std.size() == fitted, "expected ", fitted, " noise levels, got ",
                     noise_std.size());
  const std::vector<DriveData> experiments{experiment};
  ValidateDriveData(experiment, NumOutputs(model.kind), 3);
  return VisitOutputErrorModel(model, options, [&](const auto& m) {
    using Model = std::remove_cvref_t<decltype(m)>;
    constexpr int P = Model::kParameters, S = Model::kStates;
    // Scales from the given point so that z = 1 there (any scale would do).
    ParameterSet scaled = set;
    for (int j = 0; j < P; ++j) {
      scaled.at(j).fixed = false;
      scaled.at(j).lower = -std::numeric_limits<double>::infinity();
      scaled.at(j).upper = std::numeric_limits<double>::infinity();
      scaled.at(j).initial = parameters[j];
      scaled.at(j).scale = parameters[j] != 0.0 ? std::abs(parameters[j]) : 1.0;
    }
    const Eigen::VectorXd p = parameters;
    Problem<Model> problem(m, scaled, experiments, options, noise_std, p,
                           options.shooting_interval);
    problem.SetNodes(0, nodes);
    ceres::Problem ceres_problem;
    problem.Build(&ceres_problem, false);
    std::vector<double*> blocks{problem.z()};
    const Eigen::Index num_nodes = nodes.rows();
    for (Eigen::Index i = 0; i < num_nodes; ++i) blocks.push_back(problem.node(0, static_cast<std::size_t>(i)));
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = blocks;
    eo.apply_loss_function = false;
    std::vector<double> res;
    ceres::CRSMatrix crs;
    ceres_problem.Evaluate(eo, nullptr, &res, nullptr, jacobian != nullptr ? &crs : nullptr);
    const Eigen::VectorXd r = Eigen::Map<const Eigen::VectorXd>(res.data(), static_cast<Eigen::Index>(res.size()));
    if (jacobian != nullptr) {
      Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
      for (int row = 0; row < crs.num_rows; ++row) {
        for (int q = crs.rows[static_cast<std::size_t>(row)]; q < crs.rows[static_cast<std::size_t>(row) + 1]; ++q) {
          J(row, crs.cols[static_cast<std::size_t>(q)]) = crs.values[static_cast<std::size_t>(q)];
        }
      }
      // Chain rule back to units: z = p / pscale, s = x / xscale.
      const Eigen::VectorXd ps = problem.Scales();
      for (int j = 0; j < P; ++j) J.col(j) /= ps[j];
      const Eigen::VectorXd xs = problem.NodeScales();
      for (Eigen::Index i = 0; i < num_nodes; ++i) {
        for (int j = 0; j < S; ++j) J.col(P + i * S + j) /= xs[j];
      }
      *jacobian = J;
    }
    return r;
  });
}

}  // namespace ilc::identification
