#pragma once
// The multiple-shooting output-error problem for one model type (private to
// ilc::identification): the residual of one shooting interval (outputs
// simulated from the interval's node state, and the defect to the next
// node), and the Problem that owns the node variables, builds the Ceres
// problem and predicts. The driver (output_error.cpp), the NLopt start
// (global_start_internal.h) and the covariance (covariance_internal.h) use
// it.

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "ceres_parameters.h"
#include "covariance_internal.h"
#include "free_column_cost.h"
#include "ilc/core/errors.h"
#include "ilc/identification/output_error.h"
#include "model_dispatch.h"
#include "model_traits.h"

namespace ilc::identification::internal {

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
Eigen::MatrixXd SmoothedDerivative(const Eigen::Ref<const Eigen::MatrixXd>& y, double Ts);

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
    if constexpr (requires { Model::kPlantStates; }) {
      // The controller's error integral from the measured position, zero at
      // the log's start (trapezoidal rule).
      double integral = 0.0;
      std::size_t i = 0;
      for (Eigen::Index k = 0; k < d.samples() && i < nodes.size(); ++k) {
        if (k > 0) {
          integral += 0.5 * d.sample_time *
                      ((d.input[k] - d.outputs(k, 0)) + (d.input[k - 1] - d.outputs(k - 1, 0)));
        }
        if (k == nodes[i]) out(static_cast<Eigen::Index>(i++), Model::kPlantStates) = integral;
      }
    }
    return out;
  }

  double* node(std::size_t e, std::size_t i) {
    return node_storage_[e].data() + static_cast<Eigen::Index>(i) * S;
  }
  double* z() { return z_.data(); }

  /// The weight w of the continuity residuals; every interval reads it at
  /// evaluation, so a built ceres::Problem follows a change.
  void SetContinuityWeight(double w) { w_.continuity_weight = w; }
  double continuity_weight() const { return w_.continuity_weight; }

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
    // The Jacobian's columns the solver uses: the free parameters and the
    // node states (FreeColumnCost), when they are much fewer than
    // AutoDiffCostFunction would propagate.
    std::vector<bool> free(P);
    int num_free = 0;
    for (int j = 0; j < P; ++j) {
      free[static_cast<std::size_t>(j)] = !hold_parameters && !set_.at(j).fixed;
      num_free += free[static_cast<std::size_t>(j)] ? 1 : 0;
    }
    for (std::size_t e = 0; e < intervals_.size(); ++e) {
      auto& iv = intervals_[e];
      for (std::size_t i = 0; i < iv.size(); ++i) {
        const bool has_next = i + 1 < iv.size();
        using F = IntervalCost<Model>;
        auto* functor = new F(iv[i]);
        const int nr = functor->num_residuals();
        const int used = num_free + (has_next ? 2 : 1) * S;
        const int full = P + (has_next ? 2 : 1) * S;
        ceres::CostFunction* reduced = nullptr;
        // Worth it when the Jet is at most 2/3 of the full one.
        if (used <= 8 && 3 * 8 <= 2 * full) {
          reduced = new FreeColumnCost<F, P, S, 8>(functor, nr, has_next, free);
        } else if (used <= 16 && 3 * 16 <= 2 * full) {
          reduced = new FreeColumnCost<F, P, S, 16>(functor, nr, has_next, free);
        }
        if (reduced != nullptr) {
          if (has_next) {
            problem->AddResidualBlock(reduced, nullptr, z_.data(), node(e, i), node(e, i + 1));
          } else {
            problem->AddResidualBlock(reduced, nullptr, z_.data(), node(e, i));
          }
        } else if (has_next) {
          auto* cost = new ceres::AutoDiffCostFunction<F, ceres::DYNAMIC, P, S, S>(functor, nr);
          problem->AddResidualBlock(cost, nullptr, z_.data(), node(e, i), node(e, i + 1));
        } else {
          auto* cost = new ceres::AutoDiffCostFunction<F, ceres::DYNAMIC, P, S>(functor, nr);
          problem->AddResidualBlock(cost, nullptr, z_.data(), node(e, i));
        }
      }
      if constexpr (requires { Model::kPlantStates; }) {
        // The controller's error integral at the log's start is known (the
        // data's, InitialNodeStates); free, it would trade with a constant
        // disturbance torque (k_i I + tau_0 is all the plant sees).
        problem->SetManifold(node(e, 0), new ceres::SubsetManifold(S, {Model::kPlantStates}));
      }
      if constexpr (requires { Model::kHysteresisState; }) {
        // Without hysteresis (k_h held at 0) the Dahl state is constant:
        // held at 0 on every node, else its value is a torque offset that
        // trades exactly with the encoder offset e_l.
        if (set_.at(TwoMassGearDrive::kKh).fixed && z_[TwoMassGearDrive::kKh] == 0.0) {
          for (std::size_t i = 0; i < iv.size(); ++i) {
            problem->SetManifold(node(e, i), new ceres::SubsetManifold(S, {Model::kHysteresisState}));
          }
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
  std::vector<ResidualRow> RowOrigins() const {
    std::vector<ResidualRow> rows;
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

/// Ceres options of the local solve.
ceres::Solver::Options SolverOptions(const OutputErrorOptions& o);

/// Termination from Ceres' termination type.
Termination FromCeres(ceres::TerminationType t);

/// ComputeFit of every channel, plus the "deflection" y_0 f - y_1 when f != 0.
std::vector<ChannelFit> FitWithDeflection(const Eigen::Ref<const Eigen::MatrixXd>& measured,
                                          const Eigen::MatrixXd& model_out,
                                          const std::vector<std::string>& names, double f);

// The model the options select: TwoMassMotorEquation (GearMotorEquation)
// for motor_equation_only on two_mass (two_mass_gear), ClosedLoop of the
// plant with a controller, else the drive model itself.
template <typename F>
decltype(auto) VisitOutputErrorModel(const DriveModelOptions& model,
                                     const OutputErrorOptions& options, F&& f) {
  if (options.motor_equation_only) {
    if (model.kind == DriveKind::kTwoMassGear) return f(ConfiguredModel<GearMotorEquation>(model));
    return f(ConfiguredModel<TwoMassMotorEquation>(model));
  }
  if (model.controller.enabled) {
    if (model.kind == DriveKind::kTwoMass) return f(ConfiguredModel<ClosedLoop<TwoMassDrive>>(model));
    return f(ConfiguredModel<ClosedLoop<RigidDrive>>(model));
  }
  return VisitDriveModel(model, std::forward<F>(f));
}

/// Names of the outputs the estimator fits (the motor position alone for
/// motor_equation_only).
std::vector<std::string> FittedOutputNames(const DriveModelOptions& model,
                                           const OutputErrorOptions& options);

/// Validates options, model, parameters and experiments (throws
/// std::invalid_argument naming the field).
void CheckInputs(const DriveModelOptions& model, const ParameterSet& parameters,
                 const std::vector<DriveData>& experiments, const OutputErrorOptions& options);

/// The noise levels given in the options, or estimated (EstimateNoiseStd,
/// pooled over the experiments); *estimated says which.
std::vector<double> NoiseLevels(const std::vector<DriveData>& experiments,
                                const OutputErrorOptions& options, bool* estimated);

}  // namespace ilc::identification::internal
