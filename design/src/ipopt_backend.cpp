// The constrained norm-optimal law solved by Ipopt, warm started between trials.
#include <IpIpoptApplication.hpp>
#include <IpIpoptCalculatedQuantities.hpp>
#include <IpIpoptData.hpp>
#include <IpRegOptions.hpp>
#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <sstream>

#include "ilc/core/errors.h"
#include "ipopt_options.h"
#include "ipopt_qp.h"
#include "norm_optimal_internal.h"

namespace ilc::design::internal {

namespace {

// Sets option `name` from `text` as the type Ipopt registers for it.
bool SetIpoptOption(Ipopt::OptionsList& o, const std::string& name, const std::string& text) {
  const Ipopt::SmartPtr<const Ipopt::RegisteredOption> option = IpoptRegistry()->GetOption(name);
  if (!Ipopt::IsValid(option)) return false;
  double number = 0.0;
  int integer = 0;
  switch (option->Type()) {
    case Ipopt::OT_Number:
      return ParseNumber(text, &number) && o.SetNumericValue(name, number);
    case Ipopt::OT_Integer:
      return ParseInteger(text, &integer) && o.SetIntegerValue(name, integer);
    default:
      return o.SetStringValue(name, text);
  }
}

}  // namespace

// ------------------------------------------------------------------ QpTnlp

bool QpTnlp::get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                          Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) {
  n = variables;
  m = rows;
  nnz_jac_g = static_cast<Ipopt::Index>(jacobian.size());
  nnz_h_lag = static_cast<Ipopt::Index>(hessian_lower.size());
  index_style = C_STYLE;
  return true;
}

bool QpTnlp::get_bounds_info(Ipopt::Index n, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index m,
                             Ipopt::Number* gl, Ipopt::Number* gu) {
  std::copy(x_l.data(), x_l.data() + n, xl);
  std::copy(x_u.data(), x_u.data() + n, xu);
  std::copy(g_l.data(), g_l.data() + m, gl);
  std::copy(g_u.data(), g_u.data() + m, gu);
  return true;
}

bool QpTnlp::get_constraints_linearity(Ipopt::Index m, LinearityType* types) {
  std::fill(types, types + m, LINEAR);
  return true;
}

bool QpTnlp::get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x0, bool init_z,
                                Ipopt::Number* zl, Ipopt::Number* zu, Ipopt::Index m,
                                bool init_lambda, Ipopt::Number* lambda0) {
  if (init_x) {
    if (have_start) {
      std::copy(start_x.data(), start_x.data() + n, x0);
    } else {
      std::fill(x0, x0 + n, 0.0);
    }
  }
  if (init_z || init_lambda) {
    if (!have_start) return false;
    if (init_z) {
      std::copy(start_z_l.data(), start_z_l.data() + n, zl);
      std::copy(start_z_u.data(), start_z_u.data() + n, zu);
    }
    if (init_lambda) std::copy(start_lambda.data(), start_lambda.data() + m, lambda0);
  }
  return true;
}

bool QpTnlp::eval_f(Ipopt::Index n, const Ipopt::Number* z, bool /*new_x*/, Ipopt::Number& f) {
  const Eigen::Map<const Eigen::VectorXd> zv(z, n);
  f = 0.5 * zv.dot(H * zv) - g.dot(zv);
  return true;
}

bool QpTnlp::eval_grad_f(Ipopt::Index n, const Ipopt::Number* z, bool /*new_x*/,
                         Ipopt::Number* grad) {
  const Eigen::Map<const Eigen::VectorXd> zv(z, n);
  Eigen::Map<Eigen::VectorXd> gv(grad, n);
  gv.noalias() = H * zv;
  gv -= g;
  return true;
}

bool QpTnlp::eval_g(Ipopt::Index /*n*/, const Ipopt::Number* z, bool /*new_x*/, Ipopt::Index m,
                    Ipopt::Number* c) {
  std::fill(c, c + m, 0.0);
  for (const Entry& e : jacobian) c[e.row] += e.value * z[e.col];
  return true;
}

bool QpTnlp::eval_jac_g(Ipopt::Index /*n*/, const Ipopt::Number* /*z*/, bool /*new_x*/,
                        Ipopt::Index /*m*/, Ipopt::Index /*nele_jac*/, Ipopt::Index* i_row,
                        Ipopt::Index* j_col, Ipopt::Number* values) {
  if (values == nullptr) {
    for (std::size_t k = 0; k < jacobian.size(); ++k) {
      i_row[k] = jacobian[k].row;
      j_col[k] = jacobian[k].col;
    }
  } else {
    for (std::size_t k = 0; k < jacobian.size(); ++k) values[k] = jacobian[k].value;
  }
  return true;
}

bool QpTnlp::eval_h(Ipopt::Index /*n*/, const Ipopt::Number* /*z*/, bool /*new_x*/,
                    Ipopt::Number obj_factor, Ipopt::Index /*m*/, const Ipopt::Number* /*lambda*/,
                    bool /*new_lambda*/, Ipopt::Index /*nele_hess*/, Ipopt::Index* i_row,
                    Ipopt::Index* j_col, Ipopt::Number* values) {
  if (values == nullptr) {
    for (std::size_t k = 0; k < hessian_lower.size(); ++k) {
      i_row[k] = hessian_lower[k].row;
      j_col[k] = hessian_lower[k].col;
    }
  } else {
    for (std::size_t k = 0; k < hessian_lower.size(); ++k) {
      values[k] = obj_factor * hessian_lower[k].value;
    }
  }
  return true;
}

void QpTnlp::finalize_solution(Ipopt::SolverReturn return_status, Ipopt::Index n,
                               const Ipopt::Number* z, const Ipopt::Number* zl,
                               const Ipopt::Number* zu, Ipopt::Index m, const Ipopt::Number* c,
                               const Ipopt::Number* lambda_final, Ipopt::Number obj_value,
                               const Ipopt::IpoptData* ip_data,
                               Ipopt::IpoptCalculatedQuantities* ip_cq) {
  status = return_status;
  x = Eigen::Map<const Eigen::VectorXd>(z, n);
  z_l = Eigen::Map<const Eigen::VectorXd>(zl, n);
  z_u = Eigen::Map<const Eigen::VectorXd>(zu, n);
  lambda = Eigen::Map<const Eigen::VectorXd>(lambda_final, m);
  constraint_values = Eigen::Map<const Eigen::VectorXd>(c, m);
  objective = obj_value;
  iterations = ip_data != nullptr ? ip_data->iter_count() : 0;
  if (ip_cq != nullptr) {
    primal_infeasibility = ip_cq->unscaled_curr_nlp_constraint_violation(Ipopt::NORM_MAX);
    dual_infeasibility = ip_cq->unscaled_curr_dual_infeasibility(Ipopt::NORM_MAX);
    scaled_dual_infeasibility = ip_cq->curr_dual_infeasibility(Ipopt::NORM_MAX);
    complementarity = ip_cq->unscaled_curr_complementarity(0.0, Ipopt::NORM_MAX);
  }
}

// ----------------------------------------------------------- IpoptBackend
namespace {

constexpr double kInf = 1e20;  // beyond Ipopt's nlp_{lower,upper}_bound_inf
// Mehrotra's method solved the benchmark and test problems in 10-20
// iterations; on infeasible ones it ran to max_iter (500) before the filter
// re-solve could report them.
constexpr int kMehrotraIterations = 40;

const char* StatusName(Ipopt::SolverReturn s) {
  switch (s) {
    case Ipopt::SUCCESS:
      return "SUCCESS";
    case Ipopt::MAXITER_EXCEEDED:
      return "MAXITER_EXCEEDED";
    case Ipopt::CPUTIME_EXCEEDED:
      return "CPUTIME_EXCEEDED";
    case Ipopt::STOP_AT_TINY_STEP:
      return "STOP_AT_TINY_STEP";
    case Ipopt::STOP_AT_ACCEPTABLE_POINT:
      return "STOP_AT_ACCEPTABLE_POINT";
    case Ipopt::LOCAL_INFEASIBILITY:
      return "LOCAL_INFEASIBILITY";
    case Ipopt::USER_REQUESTED_STOP:
      return "USER_REQUESTED_STOP";
    case Ipopt::FEASIBLE_POINT_FOUND:
      return "FEASIBLE_POINT_FOUND";
    case Ipopt::DIVERGING_ITERATES:
      return "DIVERGING_ITERATES";
    case Ipopt::RESTORATION_FAILURE:
      return "RESTORATION_FAILURE";
    case Ipopt::ERROR_IN_STEP_COMPUTATION:
      return "ERROR_IN_STEP_COMPUTATION";
    case Ipopt::INVALID_NUMBER_DETECTED:
      return "INVALID_NUMBER_DETECTED";
    case Ipopt::TOO_FEW_DEGREES_OF_FREEDOM:
      return "TOO_FEW_DEGREES_OF_FREEDOM";
    case Ipopt::INVALID_OPTION:
      return "INVALID_OPTION";
    case Ipopt::OUT_OF_MEMORY:
      return "OUT_OF_MEMORY";
    case Ipopt::INTERNAL_ERROR:
      return "INTERNAL_ERROR";
    case Ipopt::UNASSIGNED:
      return "UNASSIGNED";
  }
  return "UNKNOWN";
}

double Bound(const Eigen::VectorXd& v, Eigen::Index c, double fallback) {
  if (v.size() == 0 || std::isinf(v[c])) return fallback;
  return v[c];
}

// A block of the condensed QP (see ipopt_qp.h): model times [first, last),
// variables z_b = [x_first (states, absent in the first block: x_d = 0),
// v_first, ..., v_{first + inputs - 1}] from column offset on.
struct CondensedBlock {
  Eigen::Index first = 0, last = 0, offset = 0, states = 0, inputs = 0, size = 0;
  Eigen::Index first_output = 0, outputs = 0;  ///< weighted outputs k in [first_output, last)
  Eigen::MatrixXd T;                           ///< (outputs p) x size: y_k = T_k z_b, stacked by k
  Eigen::MatrixXd F;                           ///< n x size: x_last = F z_b
};

// Samples per block: 2 n / m. Larger blocks mean fewer, larger dense
// fronts in MUMPS's factorisation (less overhead per front, better BLAS
// use) but denser block Hessians; at n = 20, m = 2 a cold solve took
// 4.2 s of CPU with 10 samples per block and 3.7-4.7 s with 20 to 60.
Eigen::Index BlockSamples(const NormOptimalOptions& options, const NormOptimalProblem& pr) {
  if (options.ipopt_block_samples > 0) return options.ipopt_block_samples;
  const double ratio = 2.0 * static_cast<double>(pr.n) / static_cast<double>(pr.m);
  return std::max<Eigen::Index>(1, static_cast<Eigen::Index>(std::lround(ratio)));
}

class IpoptBackend final : public Backend {
 public:
  explicit IpoptBackend(const NormOptimalOptions& options) : options_(options) {}

  void Setup(const NormOptimalProblem& pr, NormOptimalSetupSummary* /*summary*/) override {
    pr_ = &pr;
    BuildBlocks(pr);
    tnlp_ = new QpTnlp();
    QpTnlp& t = *tnlp_;
    t.variables = static_cast<int>(variables_);
    const Eigen::Index n = pr.n;
    // State continuity rows x_{first_b} - F_{b-1} z_{b-1} = 0, in time order.
    std::size_t entries = 0;
    for (std::size_t b = 1; b < blocks_.size(); ++b) {
      entries += static_cast<std::size_t>(n * (blocks_[b - 1].size + 1));
    }
    t.jacobian.clear();
    t.jacobian.reserve(entries);
    int row = 0;
    for (std::size_t b = 1; b < blocks_.size(); ++b) {
      const CondensedBlock& prev = blocks_[b - 1];
      for (Eigen::Index r = 0; r < n; ++r, ++row) {
        for (Eigen::Index j = 0; j < prev.size; ++j) {
          if (prev.F(r, j) != 0.0) {
            t.jacobian.push_back({row, static_cast<int>(prev.offset + j), -prev.F(r, j)});
          }
        }
        t.jacobian.push_back({row, static_cast<int>(blocks_[b].offset + r), 1.0});
      }
    }
    // Output rows y_k[c] = T_k[c] z_b for the bounded output channels.
    const auto& cs = pr.constraints;
    output_rows_.clear();
    for (const CondensedBlock& blk : blocks_) {
      for (Eigen::Index k = blk.first_output; k < blk.last; ++k) {
        for (Eigen::Index c = 0; c < pr.p; ++c) {
          if (Bound(cs.y_min, c, -kInf) == -kInf && Bound(cs.y_max, c, kInf) == kInf) continue;
          const Eigen::Index tr = (k - blk.first_output) * pr.p + c;
          for (Eigen::Index j = 0; j < blk.size; ++j) {
            if (blk.T(tr, j) != 0.0) {
              t.jacobian.push_back({row, static_cast<int>(blk.offset + j), blk.T(tr, j)});
            }
          }
          output_rows_.push_back({k, c});
          ++row;
        }
      }
    }
    // Rate rows u[i+1] - u[i] for channels with a rate bound, wherever one
    // of the two inputs is free.
    rate_rows_.clear();
    for (Eigen::Index c = 0; c < pr.m; ++c) {
      const bool bounded =
          Bound(cs.rate_min, c, -kInf) > -kInf || Bound(cs.rate_max, c, kInf) < kInf;
      if (!bounded) continue;
      for (Eigen::Index i = 0; i + 1 < pr.N && i < pr.free_inputs; ++i) {
        t.jacobian.push_back({row, static_cast<int>(InputColumn(i) + c), -1.0});
        if (i + 1 < pr.free_inputs) {
          t.jacobian.push_back({row, static_cast<int>(InputColumn(i + 1) + c), 1.0});
        }
        rate_rows_.push_back({i, c});
        ++row;
      }
    }
    t.rows = row;
    // Dense lower triangle of each block's Hessian T^T Q T + (S + R); the
    // full symmetric H (for f and its gradient) in compressed columns.
    Eigen::Index lower = 0, full = 0;
    for (const CondensedBlock& blk : blocks_) {
      lower += blk.size * (blk.size + 1) / 2;
      full += blk.size * blk.size;
    }
    t.hessian_lower.clear();
    t.hessian_lower.reserve(static_cast<std::size_t>(lower));
    t.H.resize(variables_, variables_);
    t.H.resizeNonZeros(full);
    int* outer = t.H.outerIndexPtr();
    int* inner = t.H.innerIndexPtr();
    double* values = t.H.valuePtr();
    Eigen::Index at = 0;
    Eigen::MatrixXd H, QT;
    for (const CondensedBlock& blk : blocks_) {
      QT.resize(blk.T.rows(), blk.size);
      for (Eigen::Index k = blk.first_output; k < blk.last; ++k) {
        const Eigen::Index r0 = (k - blk.first_output) * pr.p;
        QT.middleRows(r0, pr.p).noalias() = pr.Q.At(k) * blk.T.middleRows(r0, pr.p);
      }
      H.noalias() = blk.T.transpose() * QT;
      if (!pr.SR.IsZero()) {
        for (Eigen::Index i = 0; i < blk.inputs; ++i) {
          const Eigen::Index local = blk.states + i * pr.m;
          H.block(local, local, pr.m, pr.m) += pr.SR.At(blk.first - pr.d + i);
        }
      }
      for (Eigen::Index j = 0; j < blk.size; ++j) {
        const int c = static_cast<int>(blk.offset + j);
        outer[c] = static_cast<int>(at);
        for (Eigen::Index i = 0; i < blk.size; ++i, ++at) {
          inner[at] = static_cast<int>(blk.offset + i);
          values[at] = H(i, j);
          if (i >= j) t.hessian_lower.push_back({static_cast<int>(blk.offset + i), c, H(i, j)});
        }
      }
    }
    outer[variables_] = static_cast<int>(at);
    t.x_l.resize(t.variables);
    t.x_u.resize(t.variables);
    t.g_l.resize(t.rows);
    t.g_u.resize(t.rows);
    t.g.resize(t.variables);

    // One application per strategy, each configured once here: the cold
    // start, the monotone re-solve that detects infeasibility, the warm start.
    cold_app_ = MakeApplication(options_.ipopt_mehrotra ? Strategy::kMehrotra : Strategy::kMonotone);
    monotone_app_ = options_.ipopt_mehrotra ? MakeApplication(Strategy::kMonotone) : cold_app_;
    if (options_.ipopt_warm_start) warm_app_ = MakeApplication(Strategy::kWarm);
  }

  void ResetWarmStart() override {
    if (Ipopt::IsValid(tnlp_)) tnlp_->have_start = false;
  }

  void Solve(const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& e,
             const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd* du,
             NormOptimalSummary* summary) override {
    using T = NormOptimalSummary::Termination;
    const NormOptimalProblem& pr = *pr_;
    QpTnlp& t = *tnlp_;
    LinearTerm(u, e);
    FillBounds(u, y);
    const bool warm = options_.ipopt_warm_start && t.have_start;
    if (warm) {
      // The previous solution is du = 0 in this trial's variables (u_j is
      // the previous u_{j+1}); its multipliers carry the active set over.
      t.start_x.setZero(t.variables);
    } else {
      t.have_start = false;
    }
    t.status = Ipopt::UNASSIGNED;
    Ipopt::ApplicationReturnStatus app_status =
        (warm ? warm_app_ : cold_app_)->OptimizeTNLP(tnlp_);
    int iterations = t.iterations;
    if (!warm && options_.ipopt_mehrotra && t.status != Ipopt::SUCCESS &&
        t.status != Ipopt::STOP_AT_ACCEPTABLE_POINT) {
      // Mehrotra's steps skip the filter line search and with it Ipopt's
      // restoration phase, which is what detects infeasibility: the outcome
      // comes from a re-solve with the monotone filter method.
      t.have_start = false;
      t.status = Ipopt::UNASSIGNED;
      app_status = monotone_app_->OptimizeTNLP(tnlp_);
      iterations += t.iterations;
      t.iterations = iterations;
    }

    NormOptimalSummary::IpoptDetails& details = summary->ipopt;
    details.status = static_cast<int>(t.status);
    details.status_name = StatusName(t.status);
    details.iterations = t.iterations;
    details.objective = t.objective;
    details.complementarity = t.complementarity;
    details.warm_started = warm;
    summary->iterations = t.iterations;
    summary->primal_infeasibility = t.primal_infeasibility;
    summary->dual_infeasibility = t.dual_infeasibility;
    summary->residual = t.scaled_dual_infeasibility;

    switch (t.status) {
      case Ipopt::SUCCESS:
      case Ipopt::STOP_AT_ACCEPTABLE_POINT:
        summary->termination = T::kSolved;
        if (t.status == Ipopt::STOP_AT_ACCEPTABLE_POINT) {
          summary->message = "Ipopt stopped at an acceptable point";
        }
        break;
      case Ipopt::MAXITER_EXCEEDED:
        summary->termination = T::kMaxIterations;
        summary->message =
            "Ipopt reached max_iter = " + std::to_string(options_.ipopt_max_iterations);
        break;
      case Ipopt::LOCAL_INFEASIBILITY:
        summary->termination = T::kInfeasible;
        summary->message = DescribeInfeasibility();
        break;
      default:
        summary->termination = T::kFailed;
        summary->message = std::string("Ipopt returned ") + details.status_name +
                           " (application status " + std::to_string(static_cast<int>(app_status)) +
                           ")";
        break;
    }
    const bool usable =
        summary->termination == T::kSolved || summary->termination == T::kMaxIterations;
    if (usable) {
      du->resize(pr.free_inputs * pr.m);
      for (Eigen::Index i = 0; i < pr.free_inputs; ++i) {
        du->segment(i * pr.m, pr.m) = t.x.segment(InputColumn(i), pr.m);
      }
      t.have_start = true;
      t.start_z_l = t.z_l;
      t.start_z_u = t.z_u;
      t.start_lambda = t.lambda;
    } else {
      du->setZero(pr.free_inputs * pr.m);
      t.have_start = false;
    }
  }

 private:
  struct RateRow {
    Eigen::Index i, c;
  };
  struct OutputRow {
    Eigen::Index k, c;
  };

  enum class Strategy { kMehrotra, kMonotone, kWarm };

  // An Ipopt application with the options of `strategy`, then the caller's
  // extra options (which override them), initialised:
  //  - kMehrotra: cold start with Mehrotra's predictor-corrector (the
  //    problem is a convex QP; 14 iterations instead of 19 at N = 1e4,
  //    n = 20, m = 2, box bounds), at most kMehrotraIterations iterations;
  //  - kMonotone: cold start with the monotone Fiacco-McCormick barrier
  //    from mu = 0.1 and the filter line search, whose restoration phase
  //    detects infeasibility;
  //  - kWarm: from the previous trial's solution and multipliers. Pushes of
  //    1e-3 with a small adaptive barrier parameter took the fewest
  //    iterations on the tests' problems (1e-9 pushes were slower than a
  //    cold start: the iterate starts too close to the old bounds).
  Ipopt::SmartPtr<Ipopt::IpoptApplication> MakeApplication(Strategy strategy) const {
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
    Ipopt::OptionsList& o = *app->Options();
    o.SetIntegerValue("print_level", options_.ipopt_print_level);
    o.SetStringValue("sb", "yes");
    o.SetNumericValue("tol", options_.ipopt_tolerance);
    o.SetStringValue("linear_solver", options_.ipopt_linear_solver);
    o.SetStringValue("jac_c_constant", "yes");
    o.SetStringValue("jac_d_constant", "yes");
    o.SetStringValue("hessian_constant", "yes");
    const bool mehrotra = strategy == Strategy::kMehrotra;
    o.SetIntegerValue("max_iter", mehrotra
                                      ? std::min(kMehrotraIterations, options_.ipopt_max_iterations)
                                      : options_.ipopt_max_iterations);
    o.SetStringValue("mehrotra_algorithm", mehrotra ? "yes" : "no");
    if (strategy == Strategy::kWarm) {
      o.SetStringValue("warm_start_init_point", "yes");
      for (const char* name :
           {"warm_start_bound_push", "warm_start_bound_frac", "warm_start_slack_bound_push",
            "warm_start_slack_bound_frac", "warm_start_mult_bound_push"}) {
        o.SetNumericValue(name, 1e-3);
      }
      o.SetNumericValue("mu_init", 1e-6);
      o.SetStringValue("mu_strategy", "adaptive");
    } else {
      o.SetStringValue("warm_start_init_point", "no");
      o.SetStringValue("mu_strategy", mehrotra ? "adaptive" : "monotone");
      o.SetNumericValue("mu_init", 0.1);
    }
    ApplyExtraOptions(o);
    const Ipopt::ApplicationReturnStatus init = app->Initialize();
    ILC_CHECK_ARGUMENT(init == Ipopt::Solve_Succeeded,
                       "NormOptimalIlc (ipopt): Ipopt could not be initialised (status ",
                       static_cast<int>(init), "); check ipopt_linear_solver '",
                       options_.ipopt_linear_solver, "'");
    return app;
  }

  // The caller's extra options, after (and so over) the backend's own;
  // IsValid checked each with CheckIpoptOption.
  void ApplyExtraOptions(Ipopt::OptionsList& o) const {
    for (const auto& [name, value] : options_.ipopt_options) {
      ILC_CHECK_ARGUMENT(SetIpoptOption(o, name, value), "NormOptimalOptions.ipopt_options: ",
                         "Ipopt rejected ", name, " = '", value, "'");
    }
  }

  // Blocks of BlockSamples() samples from k = d on; within a block the
  // state and output changes are propagated from z_b.
  void BuildBlocks(const NormOptimalProblem& pr) {
    const LiftedSystem& sys = pr.system;
    block_samples_ = BlockSamples(options_, pr);
    blocks_.clear();
    Eigen::Index offset = 0;
    Eigen::MatrixXd P, next;
    for (Eigen::Index first = pr.d; first < pr.N; first += block_samples_) {
      CondensedBlock blk;
      blk.first = first;
      blk.last = std::min(first + block_samples_, pr.N);
      blk.offset = offset;
      blk.states = first > pr.d ? pr.n : 0;
      blk.inputs = std::max<Eigen::Index>(0, std::min(blk.last, pr.N - pr.r) - first);
      blk.size = blk.states + blk.inputs * pr.m;
      blk.first_output = std::max(first, pr.s);
      blk.outputs = std::max<Eigen::Index>(0, blk.last - blk.first_output);
      P.setZero(pr.n, blk.size);
      if (blk.states > 0) P.leftCols(pr.n).setIdentity();
      blk.T.setZero(blk.outputs * pr.p, blk.size);
      for (Eigen::Index k = first; k < blk.last; ++k) {
        const bool input = k < first + blk.inputs;
        const Eigen::Index v = blk.states + (k - first) * pr.m;
        if (k >= blk.first_output) {
          auto Tk = blk.T.middleRows((k - blk.first_output) * pr.p, pr.p);
          Tk.noalias() = sys.C(k) * P;
          if (input) Tk.middleCols(v, pr.m) += sys.D(k);
        }
        if (blk.last == pr.N && k + 1 == blk.last) break;  // no state after the trial
        next.noalias() = sys.A(k) * P;
        if (input) next.middleCols(v, pr.m) += sys.B(k);
        P.swap(next);
      }
      if (blk.last < pr.N) blk.F = P;
      offset += blk.size;
      blocks_.push_back(std::move(blk));
    }
    variables_ = offset;
  }

  // First column of free input i (m entries).
  Eigen::Index InputColumn(Eigen::Index i) const {
    const CondensedBlock& blk = blocks_[static_cast<std::size_t>(i / block_samples_)];
    return blk.offset + blk.states + (i % block_samples_) * pr_->m;
  }

  // g: T_b^T Q e_j on each block, -R_i u_j[i] added on v_i.
  void LinearTerm(const Eigen::Ref<const Eigen::VectorXd>& u,
                  const Eigen::Ref<const Eigen::VectorXd>& e) {
    const NormOptimalProblem& pr = *pr_;
    Eigen::VectorXd& g = tnlp_->g;
    for (const CondensedBlock& blk : blocks_) {
      qe_.resize(blk.T.rows());
      for (Eigen::Index k = blk.first_output; k < blk.last; ++k) {
        qe_.segment((k - blk.first_output) * pr.p, pr.p).noalias() =
            pr.Q.At(k) * e.segment(k * pr.p, pr.p);
      }
      g.segment(blk.offset, blk.size).noalias() = blk.T.transpose() * qe_;
      if (pr.R.IsZero()) continue;
      for (Eigen::Index j = 0; j < blk.inputs; ++j) {
        const Eigen::Index i = blk.first - pr.d + j;
        g.segment(blk.offset + blk.states + j * pr.m, pr.m).noalias() -=
            pr.R.At(i) * u.segment(i * pr.m, pr.m);
      }
    }
  }

  void FillBounds(const Eigen::Ref<const Eigen::VectorXd>& u,
                  const Eigen::Ref<const Eigen::VectorXd>& y) {
    const NormOptimalProblem& pr = *pr_;
    const auto& cs = pr.constraints;
    QpTnlp& t = *tnlp_;
    t.x_l.setConstant(-kInf);
    t.x_u.setConstant(kInf);
    for (Eigen::Index i = 0; i < pr.free_inputs; ++i) {
      for (Eigen::Index c = 0; c < pr.m; ++c) {
        const double uj = u[i * pr.m + c];
        const Eigen::Index col = InputColumn(i) + c;
        if (Bound(cs.u_min, c, -kInf) > -kInf) t.x_l[col] = cs.u_min[c] - uj;
        if (Bound(cs.u_max, c, kInf) < kInf) t.x_u[col] = cs.u_max[c] - uj;
      }
    }
    t.g_l.setZero();
    t.g_u.setZero();
    Eigen::Index row = OutputRowsBegin();
    for (const OutputRow& orow : output_rows_) {
      const double yj = y[orow.k * pr.p + orow.c];
      t.g_l[row] = Bound(cs.y_min, orow.c, -kInf) > -kInf ? cs.y_min[orow.c] - yj : -kInf;
      t.g_u[row] = Bound(cs.y_max, orow.c, kInf) < kInf ? cs.y_max[orow.c] - yj : kInf;
      ++row;
    }
    for (const RateRow& rr : rate_rows_) {
      const double current = u[(rr.i + 1) * pr.m + rr.c] - u[rr.i * pr.m + rr.c];
      t.g_l[row] = Bound(cs.rate_min, rr.c, -kInf) > -kInf ? cs.rate_min[rr.c] - current : -kInf;
      t.g_u[row] = Bound(cs.rate_max, rr.c, kInf) < kInf ? cs.rate_max[rr.c] - current : kInf;
      ++row;
    }
  }

  Eigen::Index OutputRowsBegin() const {
    return pr_->n * static_cast<Eigen::Index>(blocks_.empty() ? 0 : blocks_.size() - 1);
  }

  // Names the constraint set that makes the problem infeasible. Input
  // bounds alone are always feasible (u_min <= u_max), so the culprit is the
  // output or the rate bounds: one re-solve without the output bounds tells
  // which.
  std::string DescribeInfeasibility() {
    QpTnlp& t = *tnlp_;
    std::ostringstream os;
    os << "the constraints admit no next input (Ipopt: LOCAL_INFEASIBILITY): ";
    bool outputs_to_blame = false;
    if (!output_rows_.empty()) {
      outputs_to_blame = rate_rows_.empty();
      if (!outputs_to_blame) {
        const auto rows = static_cast<Eigen::Index>(output_rows_.size());
        t.g_l.segment(OutputRowsBegin(), rows).setConstant(-kInf);
        t.g_u.segment(OutputRowsBegin(), rows).setConstant(kInf);
        t.have_start = false;
        monotone_app_->OptimizeTNLP(tnlp_);
        outputs_to_blame =
            t.status == Ipopt::SUCCESS || t.status == Ipopt::STOP_AT_ACCEPTABLE_POINT;
      }
    }
    if (outputs_to_blame) {
      os << "the output bounds y_min/y_max cannot be met within the input"
         << (rate_rows_.empty() ? "" : " and rate") << " bounds";
    } else {
      os << "the rate bounds rate_min/rate_max cannot be met within the input bounds u_min/u_max "
         << "(note that the last s = " << pr_->s << " inputs of u_j are kept as they are)";
    }
    return os.str();
  }

  NormOptimalOptions options_;
  const NormOptimalProblem* pr_ = nullptr;
  Eigen::Index block_samples_ = 1, variables_ = 0;
  std::vector<CondensedBlock> blocks_;
  std::vector<OutputRow> output_rows_;
  std::vector<RateRow> rate_rows_;
  Eigen::VectorXd qe_;
  Ipopt::SmartPtr<QpTnlp> tnlp_;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> cold_app_, monotone_app_, warm_app_;
};

}  // namespace

std::unique_ptr<Backend> MakeIpoptBackend(const NormOptimalOptions& options) {
  return std::make_unique<IpoptBackend>(options);
}

}  // namespace ilc::design::internal
