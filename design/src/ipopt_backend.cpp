// The constrained norm-optimal law solved by Ipopt, warm started between trials.
#include <IpIpoptApplication.hpp>
#include <IpIpoptCalculatedQuantities.hpp>
#include <IpIpoptData.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "ilc/core/errors.h"
#include "ipopt_qp.h"
#include "norm_optimal_internal.h"

namespace ilc::design::internal {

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

bool QpTnlp::get_bounds_info(Ipopt::Index n, Ipopt::Number* xl, Ipopt::Number* xu,
                             Ipopt::Index m, Ipopt::Number* gl, Ipopt::Number* gu) {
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

const char* StatusName(Ipopt::SolverReturn s) {
  switch (s) {
    case Ipopt::SUCCESS: return "SUCCESS";
    case Ipopt::MAXITER_EXCEEDED: return "MAXITER_EXCEEDED";
    case Ipopt::CPUTIME_EXCEEDED: return "CPUTIME_EXCEEDED";
    case Ipopt::STOP_AT_TINY_STEP: return "STOP_AT_TINY_STEP";
    case Ipopt::STOP_AT_ACCEPTABLE_POINT: return "STOP_AT_ACCEPTABLE_POINT";
    case Ipopt::LOCAL_INFEASIBILITY: return "LOCAL_INFEASIBILITY";
    case Ipopt::USER_REQUESTED_STOP: return "USER_REQUESTED_STOP";
    case Ipopt::FEASIBLE_POINT_FOUND: return "FEASIBLE_POINT_FOUND";
    case Ipopt::DIVERGING_ITERATES: return "DIVERGING_ITERATES";
    case Ipopt::RESTORATION_FAILURE: return "RESTORATION_FAILURE";
    case Ipopt::ERROR_IN_STEP_COMPUTATION: return "ERROR_IN_STEP_COMPUTATION";
    case Ipopt::INVALID_NUMBER_DETECTED: return "INVALID_NUMBER_DETECTED";
    case Ipopt::TOO_FEW_DEGREES_OF_FREEDOM: return "TOO_FEW_DEGREES_OF_FREEDOM";
    case Ipopt::INVALID_OPTION: return "INVALID_OPTION";
    case Ipopt::OUT_OF_MEMORY: return "OUT_OF_MEMORY";
    case Ipopt::INTERNAL_ERROR: return "INTERNAL_ERROR";
    case Ipopt::UNASSIGNED: return "UNASSIGNED";
  }
  return "UNKNOWN";
}

double Bound(const Eigen::VectorXd& v, Eigen::Index c, double fallback) {
  if (v.size() == 0 || std::isinf(v[c])) return fallback;
  return v[c];
}

class IpoptBackend final : public Backend {
 public:
  explicit IpoptBackend(const NormOptimalOptions& options) : options_(options) {}

  void Setup(const NormOptimalProblem& pr, NormOptimalSetupSummary* /*summary*/) override {
    pr_ = &pr;
    layout_ = MakeSparseQpLayout(pr);
    tnlp_ = new QpTnlp();
    QpTnlp& t = *tnlp_;
    t.variables = static_cast<int>(layout_.variables);
    std::vector<Eigen::Triplet<double>> triplets;
    ConstraintTriplets(pr, layout_, &triplets);
    for (const auto& e : triplets) t.jacobian.push_back({e.row(), e.col(), e.value()});
    // Rate rows u[i+1] - u[i] for channels with a rate bound, wherever one
    // of the two inputs is free.
    const auto& cs = pr.constraints;
    int row = static_cast<int>(layout_.rows);
    rate_rows_.clear();
    for (Eigen::Index c = 0; c < pr.m; ++c) {
      const bool bounded = Bound(cs.rate_min, c, -kInf) > -kInf || Bound(cs.rate_max, c, kInf) < kInf;
      if (!bounded) continue;
      for (Eigen::Index i = 0; i + 1 < pr.N && i < pr.free_inputs; ++i) {
        const auto col = [&](Eigen::Index in) {
          return static_cast<int>(layout_.v[static_cast<std::size_t>(in + pr.d)] + c);
        };
        t.jacobian.push_back({row, col(i), -1.0});
        if (i + 1 < pr.free_inputs) t.jacobian.push_back({row, col(i + 1), 1.0});
        rate_rows_.push_back({i, c});
        ++row;
      }
    }
    t.rows = row;
    HessianLowerTriplets(pr, layout_, &triplets);
    QpTnlp::Sparse lower(layout_.variables, layout_.variables);
    lower.setFromTriplets(triplets.begin(), triplets.end());
    lower.makeCompressed();
    for (Eigen::Index j = 0; j < lower.outerSize(); ++j) {
      for (QpTnlp::Sparse::InnerIterator it(lower, j); it; ++it) {
        t.hessian_lower.push_back({static_cast<int>(it.row()), static_cast<int>(it.col()), it.value()});
      }
    }
    t.H = lower.selfadjointView<Eigen::Lower>();
    t.x_l.resize(t.variables);
    t.x_u.resize(t.variables);
    t.g_l.resize(t.rows);
    t.g_u.resize(t.rows);

    app_ = IpoptApplicationFactory();
    Ipopt::OptionsList& o = *app_->Options();
    o.SetIntegerValue("print_level", options_.ipopt_print_level);
    o.SetStringValue("sb", "yes");
    o.SetNumericValue("tol", options_.ipopt_tolerance);
    o.SetIntegerValue("max_iter", options_.ipopt_max_iterations);
    o.SetStringValue("linear_solver", options_.ipopt_linear_solver);
    o.SetStringValue("jac_c_constant", "yes");
    o.SetStringValue("jac_d_constant", "yes");
    o.SetStringValue("hessian_constant", "yes");
    for (const auto& [name, value] : options_.ipopt_string_options) {
      ILC_CHECK_ARGUMENT(o.SetStringValue(name, value), "NormOptimalOptions.ipopt_string_options: ",
                         "Ipopt rejected ", name, " = '", value, "'");
    }
    for (const auto& [name, value] : options_.ipopt_integer_options) {
      ILC_CHECK_ARGUMENT(o.SetIntegerValue(name, value), "NormOptimalOptions.ipopt_integer_options: ",
                         "Ipopt rejected ", name, " = ", value);
    }
    for (const auto& [name, value] : options_.ipopt_numeric_options) {
      ILC_CHECK_ARGUMENT(o.SetNumericValue(name, value), "NormOptimalOptions.ipopt_numeric_options: ",
                         "Ipopt rejected ", name, " = ", value);
    }
    const Ipopt::ApplicationReturnStatus init = app_->Initialize();
    ILC_CHECK_ARGUMENT(init == Ipopt::Solve_Succeeded,
                       "NormOptimalIlc (ipopt): Ipopt could not be initialised (status ",
                       static_cast<int>(init), "); check ipopt_linear_solver '",
                       options_.ipopt_linear_solver, "'");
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
    LinearTerm(pr, layout_, u, e, &t.g);
    FillBounds(u, y);
    const bool warm = options_.ipopt_warm_start && t.have_start;
    Ipopt::OptionsList& o = *app_->Options();
    if (warm) {
      // The previous solution is du = 0 in this trial's variables (u_j is
      // the previous u_{j+1}); its multipliers carry the active set over.
      // Pushes of 1e-3 with a small adaptive barrier parameter took the
      // fewest iterations on the tests' problems (1e-9 pushes were slower
      // than a cold start: the iterate starts too close to the old bounds).
      t.start_x.setZero(t.variables);
      o.SetStringValue("warm_start_init_point", "yes");
      for (const char* name : {"warm_start_bound_push", "warm_start_bound_frac",
                               "warm_start_slack_bound_push", "warm_start_slack_bound_frac",
                               "warm_start_mult_bound_push"}) {
        o.SetNumericValue(name, 1e-3);
      }
      o.SetNumericValue("mu_init", 1e-6);
      o.SetStringValue("mu_strategy", "adaptive");
    } else {
      t.have_start = false;
      o.SetStringValue("warm_start_init_point", "no");
      o.SetNumericValue("mu_init", 0.1);
      o.SetStringValue("mu_strategy", "monotone");
    }
    t.status = Ipopt::UNASSIGNED;
    const Ipopt::ApplicationReturnStatus app_status = app_->OptimizeTNLP(tnlp_);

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
        summary->message = "Ipopt reached max_iter = " + std::to_string(options_.ipopt_max_iterations);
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
    const bool usable = summary->termination == T::kSolved || summary->termination == T::kMaxIterations;
    if (usable) {
      ExtractInputs(pr, layout_, t.x, du);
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

  void FillBounds(const Eigen::Ref<const Eigen::VectorXd>& u,
                  const Eigen::Ref<const Eigen::VectorXd>& y) {
    const NormOptimalProblem& pr = *pr_;
    const auto& cs = pr.constraints;
    QpTnlp& t = *tnlp_;
    t.x_l.setConstant(-kInf);
    t.x_u.setConstant(kInf);
    for (Eigen::Index k = pr.d; k < pr.N; ++k) {
      const auto ks = static_cast<std::size_t>(k);
      if (layout_.v[ks] >= 0) {
        const Eigen::Index in = k - pr.d;
        for (Eigen::Index c = 0; c < pr.m; ++c) {
          const double uj = u[in * pr.m + c];
          const Eigen::Index col = layout_.v[ks] + c;
          if (Bound(cs.u_min, c, -kInf) > -kInf) t.x_l[col] = cs.u_min[c] - uj;
          if (Bound(cs.u_max, c, kInf) < kInf) t.x_u[col] = cs.u_max[c] - uj;
        }
      }
      if (layout_.y[ks] >= 0 && cs.HasOutputBounds()) {
        for (Eigen::Index c = 0; c < pr.p; ++c) {
          const double yj = y[k * pr.p + c];
          const Eigen::Index col = layout_.y[ks] + c;
          if (Bound(cs.y_min, c, -kInf) > -kInf) t.x_l[col] = cs.y_min[c] - yj;
          if (Bound(cs.y_max, c, kInf) < kInf) t.x_u[col] = cs.y_max[c] - yj;
        }
      }
    }
    t.g_l.setZero();
    t.g_u.setZero();
    Eigen::Index row = layout_.rows;
    for (const RateRow& rr : rate_rows_) {
      const double current = u[(rr.i + 1) * pr.m + rr.c] - u[rr.i * pr.m + rr.c];
      t.g_l[row] = Bound(cs.rate_min, rr.c, -kInf) > -kInf ? cs.rate_min[rr.c] - current : -kInf;
      t.g_u[row] = Bound(cs.rate_max, rr.c, kInf) < kInf ? cs.rate_max[rr.c] - current : kInf;
      ++row;
    }
  }

  // Names the constraint set that makes the problem infeasible. Input
  // bounds alone are always feasible (u_min <= u_max), so the culprit is the
  // output or the rate bounds: one re-solve without the output bounds tells
  // which.
  std::string DescribeInfeasibility() {
    const NormOptimalProblem& pr = *pr_;
    QpTnlp& t = *tnlp_;
    std::ostringstream os;
    os << "the constraints admit no next input (Ipopt: LOCAL_INFEASIBILITY): ";
    bool outputs_to_blame = false;
    if (pr.constraints.HasOutputBounds()) {
      outputs_to_blame = rate_rows_.empty();
      if (!outputs_to_blame) {
        for (Eigen::Index k = pr.s; k < pr.N; ++k) {
          const Eigen::Index col = layout_.y[static_cast<std::size_t>(k)];
          t.x_l.segment(col, pr.p).setConstant(-kInf);
          t.x_u.segment(col, pr.p).setConstant(kInf);
        }
        t.have_start = false;
        app_->Options()->SetStringValue("warm_start_init_point", "no");
        app_->Options()->SetNumericValue("mu_init", 0.1);
        app_->OptimizeTNLP(tnlp_);
        outputs_to_blame = t.status == Ipopt::SUCCESS || t.status == Ipopt::STOP_AT_ACCEPTABLE_POINT;
      }
    }
    if (outputs_to_blame) {
      os << "the output bounds y_min/y_max cannot be met within the input"
         << (rate_rows_.empty() ? "" : " and rate") << " bounds";
    } else {
      os << "the rate bounds rate_min/rate_max cannot be met within the input bounds u_min/u_max "
         << "(note that the last s = " << pr.s << " inputs of u_j are kept as they are)";
    }
    return os.str();
  }

  NormOptimalOptions options_;
  const NormOptimalProblem* pr_ = nullptr;
  SparseQpLayout layout_;
  std::vector<RateRow> rate_rows_;
  Ipopt::SmartPtr<QpTnlp> tnlp_;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app_;
};

}  // namespace

std::unique_ptr<Backend> MakeIpoptBackend(const NormOptimalOptions& options) {
  return std::make_unique<IpoptBackend>(options);
}

}  // namespace ilc::design::internal
