// The constrained norm-optimal law by a primal-dual interior-point method
// on the LQ structure of the problem (states as variables):
//  - Mehrotra's predictor-corrector (S. Mehrotra, "On the implementation of
//    a primal-dual interior point method", SIAM J. Optim. 2(4), 1992);
//  - each Newton system is an LQ problem with the barrier's diagonal
//    terms added to the stage weights, solved by one Riccati factorisation
//    over the trial and two backward/forward sweeps (C. V. Rao, S. J. Wright
//    and J. B. Rawlings, "Application of interior-point methods to model
//    predictive control", J. Optim. Theory Appl. 99(3), 1998);
//  - the structure (stage data, Riccati kernel apart from the IPM loop,
//    rate bounds through an augmented state, dense fixed-size stage
//    kernels) follows G. Frison and M. Diehl, "HPIPM: a high-performance
//    quadratic programming framework for model predictive control",
//    IFAC-PapersOnLine 53(2), 2020.
//
// Constraints are rows lo <= a^T [x_t; v_t] <= hi of one stage: input
// bounds on v, rate bounds v_t - w_t and output bounds C x + D v. With rate
// bounds the state is augmented by w_t = v_{t-1} and the stage variable is
// the rate delta_t = v_t - w_t (see lq_riccati.h): a rate bound is a bound
// on delta_t, an input bound one on w_t + delta_t, and the last rate row,
// whose second input is not free, is -(w_t + delta_t). Each finite side has a slack s >= 0 and a
// multiplier lambda >= 0. Infeasibility: rate and input bounds are checked
// exactly per channel before the iterations (interval propagation); any
// other infeasibility is reported when the iterates' multipliers grow
// without bound along a Farkas direction (A^T lambda = 0 on the dynamics,
// b^T lambda > 0), checked every iteration. The objective is strictly
// convex (Setup refuses singular problems), so it is never unbounded.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <vector>

#include "ilc/core/errors.h"
#include "lq_riccati.h"
#include "norm_optimal_internal.h"

namespace ilc::design::internal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

enum class RowKind : std::uint8_t { kInput, kRate2, kRate1, kOutput };
struct Row {
  Eigen::Index t = 0;  // stage
  Eigen::Index c = 0;  // channel
  RowKind kind = RowKind::kInput;
};

bool Finite(const Eigen::VectorXd& v, Eigen::Index c, bool lower) {
  if (v.size() == 0) return false;
  return lower ? v[c] > -kInf : v[c] < kInf;
}

class IpmCore {
 public:
  virtual ~IpmCore() = default;
  virtual void Solve(const Eigen::Ref<const Eigen::VectorXd>& u,
                     const Eigen::Ref<const Eigen::VectorXd>& e,
                     const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd* du,
                     NormOptimalSummary* summary) = 0;
  virtual void ResetWarmStart() = 0;
};

template <int NX, int NU, int NY>
class Ipm final : public IpmCore {
  using Lq = LqRiccati<NX, NU, NY>;
  using VecX = typename Lq::VecX;
  using VecU = typename Lq::VecU;
  using VecY = typename Lq::VecY;
  using MatXX = typename Lq::MatXX;
  using MatUX = typename Lq::MatUX;
  using MatUU = typename Lq::MatUU;

 public:
  Ipm(const NormOptimalOptions& options, const NormOptimalProblem& pr, bool augment)
      : options_(options), pr_(pr), augment_(augment) {
    lq_.Build(pr, augment);
    BuildRows();
    const Eigen::Index T = lq_.T, nx = lq_.nx, m = lq_.m;
    X_.setZero(T * nx);
    V_.setZero(T * m);
    dX_.setZero(T * nx);
    dV_.setZero(T * m);
    const auto R = static_cast<Eigen::Index>(rows_.size());
    for (Eigen::VectorXd* v : {&lo_, &hi_, &ml_, &mu_, &tl_, &tu_, &ll_, &lu_, &g_, &rl_, &ru_, &W_,
                               &gamma_, &dg_, &dtl_, &dtu_, &dll_, &dlu_, &atl_, &atu_, &all_,
                               &alu_, &prev_ll_, &prev_lu_}) {
      v->setZero(R);
    }
    rho_.setZero(T * m);
    gx_.setZero(nx);
    cy_.setZero(lq_.p);
    dy_.setZero(lq_.p);
    ey_.setZero(lq_.p);
    gv_.setZero(m);
    vin_.setZero(m);
    // The unconstrained problem must be strictly convex.
    const Eigen::Index bad = lq_.Factor([](Eigen::Index, VecY&, VecX&, MatUX&, MatUU&) {});
    ILC_CHECK_ARGUMENT(bad < 0, "NormOptimalIlc (ipm): the problem is singular at input sample ",
                       bad,
                       ": some input combination changes no weighted error and is not weighted "
                       "by S or R; add S or R");
  }

  void ResetWarmStart() override { have_start_ = false; }

  void Solve(const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& e,
             const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd* du,
             NormOptimalSummary* summary) override;

 private:
  void BuildRows();
  void FillBounds(const Eigen::Ref<const Eigen::VectorXd>& u,
                  const Eigen::Ref<const Eigen::VectorXd>& y);
  bool CheckRateFeasibility(const Eigen::Ref<const Eigen::VectorXd>& u, std::string* why) const;
  // Row values a^T z for the stage variables in (X, V).
  void RowValues(const Eigen::VectorXd& X, const Eigen::VectorXd& V, Eigen::VectorXd* g);
  // gradient of f at (X_, V_) minus sum a (mult_l - mult_u) at stage t.
  void StageGradient(Eigen::Index t, const Eigen::VectorXd& coef, bool with_f,
                     Eigen::Ref<VecX> gx, Eigen::Ref<VecU> gv);
  double Objective();
  // Reduced stationarity |rho|_inf for multipliers coef (= ll - lu) with f.
  double ReducedGradient(const Eigen::VectorXd& coef, bool with_f);
  void Direction(bool corrector, double sigma_mu);
  double MaxStep(double tau) const;

  const NormOptimalOptions& options_;
  const NormOptimalProblem& pr_;
  const bool augment_;  // stage variable delta_t = v_t - w_t
  Lq lq_;
  std::vector<Row> rows_;
  std::vector<Eigen::Index> row_begin_;  // by stage, T + 1
  bool have_start_ = false;
  // Trial data, valid during Solve.
  const Eigen::Ref<const Eigen::VectorXd>* u_ = nullptr;
  const Eigen::Ref<const Eigen::VectorXd>* e_ = nullptr;
  // Primal (X, V), rows: bounds, masks (1 if the side is finite), slacks,
  // multipliers, residuals, directions.
  Eigen::VectorXd X_, V_, dX_, dV_;
  Eigen::VectorXd lo_, hi_, ml_, mu_, tl_, tu_, ll_, lu_, g_, rl_, ru_, W_, gamma_, dg_, dtl_, dtu_,
      dll_, dlu_, atl_, atu_, all_, alu_, prev_ll_, prev_lu_;
  Eigen::VectorXd rho_, coef_;
  VecX gx_;
  VecU gv_, vin_;
  VecY cy_, dy_, ey_;
};

template <int NX, int NU, int NY>
void Ipm<NX, NU, NY>::BuildRows() {
  const NormOptimalProblem& pr = pr_;
  const auto& cs = pr.constraints;
  const Eigen::Index T = lq_.T, Nf = pr.free_inputs;
  rows_.clear();
  row_begin_.assign(static_cast<std::size_t>(T + 1), 0);
  for (Eigen::Index t = 0; t < T; ++t) {
    row_begin_[static_cast<std::size_t>(t)] = static_cast<Eigen::Index>(rows_.size());
    const Eigen::Index k = pr.d + t;
    for (Eigen::Index c = 0; c < pr.m; ++c) {
      const bool rate = Finite(cs.rate_min, c, true) || Finite(cs.rate_max, c, false);
      if (t < Nf && (Finite(cs.u_min, c, true) || Finite(cs.u_max, c, false))) {
        rows_.push_back({t, c, RowKind::kInput});
      }
      // Rate row i = t - 1 (both inputs free) lives at stage t on v_t - w_t;
      // row i = Nf - 1 (second input fixed, exists if Nf < N) on -v_t.
      if (rate && t >= 1 && t < Nf) rows_.push_back({t, c, RowKind::kRate2});
      if (rate && t == Nf - 1 && Nf < pr.N) rows_.push_back({t, c, RowKind::kRate1});
    }
    if (pr.HasOutput(k)) {
      for (Eigen::Index c = 0; c < pr.p; ++c) {
        if (Finite(cs.y_min, c, true) || Finite(cs.y_max, c, false)) {
          rows_.push_back({t, c, RowKind::kOutput});
        }
      }
    }
  }
  row_begin_[static_cast<std::size_t>(T)] = static_cast<Eigen::Index>(rows_.size());
}

template <int NX, int NU, int NY>
void Ipm<NX, NU, NY>::FillBounds(const Eigen::Ref<const Eigen::VectorXd>& u,
                                 const Eigen::Ref<const Eigen::VectorXd>& y) {
  const auto& cs = pr_.constraints;
  const Eigen::Index m = pr_.m, p = pr_.p;
  for (std::size_t j = 0; j < rows_.size(); ++j) {
    const Row& row = rows_[j];
    const auto r = static_cast<Eigen::Index>(j);
    double lo = -kInf, hi = kInf, shift = 0.0;
    const Eigen::Index i = row.t;  // input index of stage t
    switch (row.kind) {
      case RowKind::kInput:
        if (cs.u_min.size() > 0) lo = cs.u_min[row.c];
        if (cs.u_max.size() > 0) hi = cs.u_max[row.c];
        shift = u[i * m + row.c];
        break;
      case RowKind::kRate2:  // u[i+1] - u[i], i = t - 1
        if (cs.rate_min.size() > 0) lo = cs.rate_min[row.c];
        if (cs.rate_max.size() > 0) hi = cs.rate_max[row.c];
        shift = u[i * m + row.c] - u[(i - 1) * m + row.c];
        break;
      case RowKind::kRate1:  // u[i+1] - u[i], i = t, u[i+1] fixed
        if (cs.rate_min.size() > 0) lo = cs.rate_min[row.c];
        if (cs.rate_max.size() > 0) hi = cs.rate_max[row.c];
        shift = u[(i + 1) * m + row.c] - u[i * m + row.c];
        break;
      case RowKind::kOutput:
        if (cs.y_min.size() > 0) lo = cs.y_min[row.c];
        if (cs.y_max.size() > 0) hi = cs.y_max[row.c];
        shift = y[(pr_.d + row.t) * p + row.c];
        break;
    }
    ml_[r] = lo > -kInf ? 1.0 : 0.0;
    mu_[r] = hi < kInf ? 1.0 : 0.0;
    lo_[r] = lo > -kInf ? lo - shift : 0.0;
    hi_[r] = hi < kInf ? hi - shift : 0.0;
  }
}

// Per channel, the set of values u_{j+1}[i] can take given the input bounds
// and the rate bounds to the previous samples, propagated forward; the last
// s inputs are fixed at u_j.
template <int NX, int NU, int NY>
bool Ipm<NX, NU, NY>::CheckRateFeasibility(const Eigen::Ref<const Eigen::VectorXd>& u,
                                           std::string* why) const {
  const auto& cs = pr_.constraints;
  const Eigen::Index m = pr_.m, N = pr_.N, Nf = pr_.free_inputs;
  for (Eigen::Index c = 0; c < m; ++c) {
    const double rlo = cs.rate_min.size() > 0 ? cs.rate_min[c] : -kInf;
    const double rhi = cs.rate_max.size() > 0 ? cs.rate_max[c] : kInf;
    if (!(rlo > -kInf || rhi < kInf)) continue;
    const double ulo = cs.u_min.size() > 0 ? cs.u_min[c] : -kInf;
    const double uhi = cs.u_max.size() > 0 ? cs.u_max[c] : kInf;
    double lo = ulo, hi = uhi;
    const Eigen::Index last = std::min(N - 1, Nf);  // rate rows i < last
    for (Eigen::Index i = 0; i < last; ++i) {
      double nlo = lo + rlo, nhi = hi + rhi;
      if (i + 1 < Nf) {
        nlo = std::max(nlo, ulo);
        nhi = std::min(nhi, uhi);
      } else {
        const double fixed = u[(i + 1) * m + c];
        nlo = std::max(nlo, fixed);
        nhi = std::min(nhi, fixed);
      }
      const double tol = 1e-12 * std::max({1.0, std::abs(nlo), std::abs(nhi)});
      if (nlo > nhi + tol) {
        std::ostringstream os;
        os << "the rate bounds rate_min/rate_max cannot be met within the input bounds "
              "u_min/u_max: channel "
           << c << " has no value at input sample " << i + 1;
        if (i + 1 >= Nf) os << " (one of the last s = " << pr_.s << " inputs, kept as u_j)";
        *why = os.str();
        return false;
      }
      lo = nlo;
      hi = nhi;
    }
  }
  return true;
}

template <int NX, int NU, int NY>
void Ipm<NX, NU, NY>::RowValues(const Eigen::VectorXd& X, const Eigen::VectorXd& V,
                                Eigen::VectorXd* g) {
  const Eigen::Index nx = lq_.nx, m = lq_.m, n = lq_.n;
  for (Eigen::Index t = 0; t < lq_.T; ++t) {
    const Eigen::Index b = row_begin_[static_cast<std::size_t>(t)],
                       end = row_begin_[static_cast<std::size_t>(t + 1)];
    if (b == end) continue;
    const auto x = X.segment(t * nx, nx);
    const auto v = V.segment(t * m, m);
    bool have_dy = false;
    for (Eigen::Index r = b; r < end; ++r) {
      const Row& row = rows_[static_cast<std::size_t>(r)];
      switch (row.kind) {
        case RowKind::kInput:
          (*g)[r] = augment_ ? x[n + row.c] + v[row.c] : v[row.c];
          break;
        case RowKind::kRate2:
          (*g)[r] = v[row.c];
          break;
        case RowKind::kRate1:
          (*g)[r] = -(x[n + row.c] + v[row.c]);
          break;
        case RowKind::kOutput:
          if (!have_dy) {
            dy_.noalias() = lq_.C(t) * x;
            if (lq_.HasInput(t)) dy_.noalias() += lq_.D(t) * v;
            have_dy = true;
          }
          (*g)[r] = dy_[row.c];
          break;
      }
    }
  }
}

template <int NX, int NU, int NY>
void Ipm<NX, NU, NY>::StageGradient(Eigen::Index t, const Eigen::VectorXd& coef, bool with_f,
                                    Eigen::Ref<VecX> gx, Eigen::Ref<VecU> gv) {
  const Eigen::Index nx = lq_.nx, m = lq_.m, n = lq_.n;
  const bool input = lq_.HasInput(t), output = lq_.HasOutput(t);
  gx.setZero();
  gv.setZero();
  cy_.setZero();
  const auto x = X_.segment(t * nx, nx);
  const auto v = V_.segment(t * m, m);
  if (with_f) {
    if (output) {
      const Eigen::Index k = pr_.d + t;
      dy_.noalias() = lq_.C(t) * x;
      if (input) dy_.noalias() += lq_.D(t) * v;
      dy_ -= e_->segment(k * lq_.p, lq_.p);
      cy_.noalias() = lq_.Qy(t) * dy_;
    }
    if (input) {
      vin_ = v;
      if (augment_) vin_ += x.tail(m);
      gv.noalias() += lq_.SR(t) * vin_;
      gv.noalias() += lq_.R(t) * u_->segment(t * m, m);
      if (augment_) gx.tail(m) += gv;
    }
  }
  const Eigen::Index b = row_begin_[static_cast<std::size_t>(t)],
                     end = row_begin_[static_cast<std::size_t>(t + 1)];
  bool output_rows = false;
  for (Eigen::Index r = b; r < end; ++r) {
    const Row& row = rows_[static_cast<std::size_t>(r)];
    const double a = -coef[r];
    switch (row.kind) {
      case RowKind::kInput:
        gv[row.c] += a;
        if (augment_) gx[n + row.c] += a;
        break;
      case RowKind::kRate2:
        gv[row.c] += a;
        break;
      case RowKind::kRate1:
        gv[row.c] -= a;
        gx[n + row.c] -= a;
        break;
      case RowKind::kOutput:
        cy_[row.c] += a;
        output_rows = true;
        break;
    }
  }
  if ((with_f && output) || output_rows) {
    gx.noalias() += lq_.C(t).transpose() * cy_;
    if (input) gv.noalias() += lq_.D(t).transpose() * cy_;
  }
}

template <int NX, int NU, int NY>
double Ipm<NX, NU, NY>::Objective() {
  const Eigen::Index nx = lq_.nx, m = lq_.m, p = lq_.p;
  double f = 0.0;
  for (Eigen::Index t = 0; t < lq_.T; ++t) {
    const bool input = lq_.HasInput(t);
    const auto x = X_.segment(t * nx, nx);
    const auto v = V_.segment(t * m, m);
    if (lq_.HasOutput(t)) {
      dy_.noalias() = lq_.C(t) * x;
      if (input) dy_.noalias() += lq_.D(t) * v;
      ey_.noalias() = lq_.Qy(t) * dy_;
      f += 0.5 * dy_.dot(ey_) - ey_.dot(e_->segment((pr_.d + t) * p, p));
    }
    if (input) {
      vin_ = v;
      if (augment_) vin_ += x.tail(m);
      gv_.noalias() = lq_.SR(t) * vin_;
      f += 0.5 * vin_.dot(gv_);
      gv_.noalias() = lq_.R(t) * u_->segment(t * m, m);
      f += vin_.dot(gv_);
    }
  }
  return f;
}

template <int NX, int NU, int NY>
double Ipm<NX, NU, NY>::ReducedGradient(const Eigen::VectorXd& coef, bool with_f) {
  double worst = 0.0;
  lq_.Reduce([&](Eigen::Index t, VecX& gx,
                 VecU& gv) { StageGradient(t, coef, with_f, gx, gv); },
             [&](Eigen::Index t, const VecU& rho) {
               rho_.segment(t * lq_.m, lq_.m) = rho;
               worst = std::max(worst, rho.cwiseAbs().maxCoeff());
             });
  return worst;
}

// The Newton direction for the current barrier weights (already factored):
// predictor (sigma_mu = 0, no second-order term) or corrector.
template <int NX, int NU, int NY>
void Ipm<NX, NU, NY>::Direction(bool corrector, double sigma_mu) {
  // Complementarity right-hand sides rc and gamma (see the file comment):
  // dlambda_l = (rc_l - lambda_l dt_l) / t_l with dt_l = a^T dz + r_l.
  for (Eigen::Index r = 0; r < lo_.size(); ++r) {
    double g = 0.0;
    if (ml_[r] > 0.0) {
      double rc = -ll_[r] * tl_[r] + sigma_mu;
      if (corrector) rc -= all_[r] * atl_[r];
      dll_[r] = rc;  // kept for the recovery below
      g += (rc - ll_[r] * rl_[r]) / tl_[r];
    }
    if (mu_[r] > 0.0) {
      double rc = -lu_[r] * tu_[r] + sigma_mu;
      if (corrector) rc -= alu_[r] * atu_[r];
      dlu_[r] = rc;
      g -= (rc - lu_[r] * ru_[r]) / tu_[r];
    }
    gamma_[r] = g;
  }
  // Linear term: the stationarity residual (f's gradient minus
  // a (lambda_l - lambda_u)) minus a gamma.
  coef_ = ll_ - lu_ + gamma_;
  const Eigen::Index nx = lq_.nx, m = lq_.m;
  lq_.Solve([&](Eigen::Index t, VecX& q, VecU& r) { StageGradient(t, coef_, true, q, r); },
            [&](Eigen::Index t, const VecX& x, const VecU& v) {
              dX_.segment(t * nx, nx) = x;
              dV_.segment(t * m, m) = v;
            });
  RowValues(dX_, dV_, &dg_);
  for (Eigen::Index r = 0; r < lo_.size(); ++r) {
    if (ml_[r] > 0.0) {
      dtl_[r] = dg_[r] + rl_[r];
      dll_[r] = (dll_[r] - ll_[r] * dtl_[r]) / tl_[r];
    } else {
      dtl_[r] = dll_[r] = 0.0;
    }
    if (mu_[r] > 0.0) {
      dtu_[r] = -dg_[r] + ru_[r];
      dlu_[r] = (dlu_[r] - lu_[r] * dtu_[r]) / tu_[r];
    } else {
      dtu_[r] = dlu_[r] = 0.0;
    }
  }
}

template <int NX, int NU, int NY>
double Ipm<NX, NU, NY>::MaxStep(double tau) const {
  double alpha = 1.0 / tau;
  for (Eigen::Index r = 0; r < lo_.size(); ++r) {
    if (ml_[r] > 0.0) {
      if (dtl_[r] < 0.0) alpha = std::min(alpha, -tl_[r] / dtl_[r]);
      if (dll_[r] < 0.0) alpha = std::min(alpha, -ll_[r] / dll_[r]);
    }
    if (mu_[r] > 0.0) {
      if (dtu_[r] < 0.0) alpha = std::min(alpha, -tu_[r] / dtu_[r]);
      if (dlu_[r] < 0.0) alpha = std::min(alpha, -lu_[r] / dlu_[r]);
    }
  }
  return std::min(1.0, tau * alpha);
}

template <int NX, int NU, int NY>
void Ipm<NX, NU, NY>::Solve(const Eigen::Ref<const Eigen::VectorXd>& u,
                            const Eigen::Ref<const Eigen::VectorXd>& e,
                            const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd* du,
                            NormOptimalSummary* summary) {
  using Term = NormOptimalSummary::Termination;
  auto& details = summary->interior_point;
  const Eigen::Index T = lq_.T, m = lq_.m, Nf = pr_.free_inputs;
  u_ = &u;
  e_ = &e;
  du->setZero(Nf * m);
  const bool warm = options_.ipm_warm_start && have_start_;
  details.warm_started = warm;
  have_start_ = false;

  std::string why;
  if (!CheckRateFeasibility(u, &why)) {
    summary->termination = Term::kInfeasible;
    summary->message = why;
    details.status_name = "INFEASIBLE";
    return;
  }
  FillBounds(u, y);
  const Eigen::Index rows = lo_.size();
  const double sides = std::max(1.0, ml_.sum() + mu_.sum());

  // Scales: the reduced gradient at du = 0 without multipliers (dual), the
  // bounds (primal).
  X_.setZero();
  V_.setZero();
  Eigen::VectorXd zero_coef = Eigen::VectorXd::Zero(rows);
  const double scale_d = std::max(1e-12, ReducedGradient(zero_coef, true));
  double scale_p = 1.0;
  for (Eigen::Index r = 0; r < rows; ++r) {
    if (ml_[r] > 0.0) scale_p = std::max(scale_p, std::abs(lo_[r]));
    if (mu_[r] > 0.0) scale_p = std::max(scale_p, std::abs(hi_[r]));
  }

  // Starting point: du = 0 (it satisfies the dynamics), slacks pushed into
  // the interior, multipliers of the size of the gradient; a warm start
  // keeps the previous multipliers (the previous solution is du = 0 in
  // this trial's variables) and pushes less.
  RowValues(X_, V_, &g_);
  // The warm start's push (and floor on the kept multipliers, relative to
  // the cold start's) from the benchmark's learning loop at N = 1e3 and 1e4
  // (a plant 10 % off the model): 1e-3 left the rate-bounded problem badly
  // centred (25 iterations against 16 cold at N = 1e4); 3e-2 (input
  // bounds) and 1e-1 (rate bounds, augmented state) took 8-9 and 11-13.
  const double warm_push = augment_ ? 1e-1 : 3e-2;
  const double push = warm ? warm_push : 1e-1;
  const double lfloor = warm_push;
  for (Eigen::Index r = 0; r < rows; ++r) {
    const double width = ml_[r] > 0.0 && mu_[r] > 0.0 ? hi_[r] - lo_[r] : kInf;
    const double floor = push * std::min(std::isfinite(width) ? std::max(width, 1e-12) : kInf,
                                         std::max(1.0, std::abs(g_[r])) * scale_p);
    const double lambda0 = push * scale_d;
    if (ml_[r] > 0.0) {
      tl_[r] = std::max(g_[r] - lo_[r], floor);
      ll_[r] = warm ? std::max(prev_ll_[r], lambda0 * lfloor) : lambda0;
    } else {
      tl_[r] = 1.0;
      ll_[r] = 0.0;
    }
    if (mu_[r] > 0.0) {
      tu_[r] = std::max(hi_[r] - g_[r], floor);
      lu_[r] = warm ? std::max(prev_lu_[r], lambda0 * lfloor) : lambda0;
    } else {
      tu_[r] = 1.0;
      lu_[r] = 0.0;
    }
  }

  const double tol = options_.ipm_tolerance;
  Term outcome = Term::kMaxIterations;
  int it = 0;
  double dual = 0.0, primal = 0.0, mu = 0.0, complementarity = 0.0;
  for (;; ++it) {
    // Residuals at the current iterate.
    RowValues(X_, V_, &g_);
    primal = 0.0;
    for (Eigen::Index r = 0; r < rows; ++r) {
      rl_[r] = ml_[r] > 0.0 ? g_[r] - lo_[r] - tl_[r] : 0.0;
      ru_[r] = mu_[r] > 0.0 ? hi_[r] - g_[r] - tu_[r] : 0.0;
      primal = std::max({primal, std::abs(rl_[r]), std::abs(ru_[r])});
    }
    coef_ = ll_ - lu_;
    dual = ReducedGradient(coef_, true);
    // Mean complementarity for the centring, the largest for the test: one
    // weakly active bound can hold most of it.
    double comp_max = 0.0, comp_sum = 0.0;
    for (Eigen::Index r = 0; r < rows; ++r) {
      const double cl = ml_[r] * ll_[r] * tl_[r], cu = mu_[r] * lu_[r] * tu_[r];
      comp_sum += cl + cu;
      comp_max = std::max({comp_max, cl, cu});
    }
    mu = comp_sum / sides;
    complementarity = comp_max;
    // The duality gap sum lambda s too, against the objective: the
    // largest product alone let 1e4 small ones add up to 1e-11 of J.
    const double gap_scale = std::max(1.0, std::abs(Objective()));
    if (dual <= tol * scale_d && primal <= tol * scale_p && comp_max <= tol * scale_d * scale_p &&
        comp_sum <= tol * gap_scale) {
      outcome = Term::kSolved;
      break;
    }
    if (rows == 0 && dual <= tol * scale_d) {
      outcome = Term::kSolved;
      break;
    }
    // Farkas direction: the multipliers have grown far beyond the
    // gradient's scale and A^T lambda vanishes on the dynamics while
    // b^T lambda > 0 (no z can satisfy the rows).
    const double lam = rows > 0 ? std::max(ll_.maxCoeff(), lu_.maxCoeff()) : 0.0;
    if (it > 0 && lam > 1e6 * scale_d) {
      double blam = 0.0;
      for (Eigen::Index r = 0; r < rows; ++r) blam += lo_[r] * ll_[r] * ml_[r] - hi_[r] * lu_[r] * mu_[r];
      const double farkas = ReducedGradient(coef_, false);
      if (blam > 0.0 && farkas <= 1e-6 * lam) {
        outcome = Term::kInfeasible;
        break;
      }
    }
    if (it >= options_.ipm_max_iterations) break;

    // Barrier weights and one factorisation.
    for (Eigen::Index r = 0; r < rows; ++r) {
      W_[r] = ml_[r] * ll_[r] / tl_[r] + mu_[r] * lu_[r] / tu_[r];
    }
    const Eigen::Index n = lq_.n;
    const Eigen::Index bad = lq_.Factor([&](Eigen::Index t, VecY& wy, VecX& qd, MatUX& S, MatUU& Ruu) {
      const Eigen::Index b = row_begin_[static_cast<std::size_t>(t)],
                         end = row_begin_[static_cast<std::size_t>(t + 1)];
      for (Eigen::Index r = b; r < end; ++r) {
        const Row& row = rows_[static_cast<std::size_t>(r)];
        const double w = W_[r];
        switch (row.kind) {
          case RowKind::kInput:
          case RowKind::kRate1:
            Ruu(row.c, row.c) += w;
            if (augment_) {  // on w + delta
              qd[n + row.c] += w;
              S(row.c, n + row.c) += w;
            }
            break;
          case RowKind::kRate2:
            Ruu(row.c, row.c) += w;
            break;
          case RowKind::kOutput:
            wy[row.c] += w;
            break;
        }
      }
    }, /*per_pivot_test=*/true);
    if (bad >= 0) {
      // Near the solution the barrier terms of active rate bounds grow to
      // 1e12 and more times the rest of the stage weight, and rounding in
      // the Riccati recursion can make a Newton system indefinite: the
      // iterate is kept if it meets 100 times the tolerance.
      const double loose = 100.0 * tol;
      if (dual <= loose * scale_d && primal <= loose * scale_p &&
          complementarity <= loose * scale_d * scale_p) {
        outcome = Term::kSolved;
        why = "stopped at 100 ipm_tolerance: the Newton system lost definiteness in rounding";
      } else {
        outcome = Term::kFailed;
        why = "the Newton system is not positive definite at input sample " + std::to_string(bad);
      }
      break;
    }
    // Predictor.
    Direction(false, 0.0);
    const double alpha_aff = MaxStep(1.0);
    double mu_aff = 0.0;
    for (Eigen::Index r = 0; r < rows; ++r) {
      if (ml_[r] > 0.0) mu_aff += (ll_[r] + alpha_aff * dll_[r]) * (tl_[r] + alpha_aff * dtl_[r]);
      if (mu_[r] > 0.0) mu_aff += (lu_[r] + alpha_aff * dlu_[r]) * (tu_[r] + alpha_aff * dtu_[r]);
    }
    mu_aff /= sides;
    const double sigma = rows > 0 ? std::pow(std::clamp(mu_aff / mu, 0.0, 1.0), 3) : 0.0;
    atl_ = dtl_;
    atu_ = dtu_;
    all_ = dll_;
    alu_ = dlu_;
    // Corrector.
    if (rows > 0) Direction(true, sigma * mu);
    const double alpha = rows > 0 ? MaxStep(0.995) : 1.0;
    X_ += alpha * dX_;
    V_ += alpha * dV_;
    tl_ += alpha * dtl_;
    tu_ += alpha * dtu_;
    ll_ += alpha * dll_;
    lu_ += alpha * dlu_;
  }

  details.iterations = it;
  details.primal_residual = primal;
  details.dual_residual = dual;
  details.complementarity = complementarity;
  summary->iterations = it;
  summary->primal_infeasibility = primal;
  summary->dual_infeasibility = dual;
  summary->residual = dual / scale_d;
  summary->termination = outcome;
  switch (outcome) {
    case Term::kSolved:
      details.status_name = "SOLVED";
      summary->message = why;
      break;
    case Term::kMaxIterations:
      details.status_name = "MAX_ITERATIONS";
      summary->message = "the interior-point method reached ipm_max_iterations = " +
                         std::to_string(options_.ipm_max_iterations) + " (mu " +
                         std::to_string(mu) + ")";
      break;
    case Term::kInfeasible: {
      details.status_name = "INFEASIBLE";
      // The rows carrying the certificate name the constraint set.
      Eigen::Index worst = 0;
      double big = -1.0;
      for (Eigen::Index r = 0; r < rows; ++r) {
        const double v = std::max(ll_[r], lu_[r]);
        if (v > big) {
          big = v;
          worst = r;
        }
      }
      const Row& row = rows_[static_cast<std::size_t>(worst)];
      std::ostringstream os;
      os << "the constraints admit no next input: ";
      if (row.kind == RowKind::kOutput) {
        os << "the output bounds y_min/y_max cannot be met within the input and rate bounds "
              "(channel "
           << row.c << ", output sample " << pr_.d + row.t << ")";
      } else {
        os << "the rate bounds rate_min/rate_max cannot be met within the input bounds "
              "u_min/u_max (channel "
           << row.c << ", input sample " << row.t << ")";
      }
      summary->message = os.str();
      break;
    }
    default:
      details.status_name = "FAILED";
      summary->message = why;
      break;
  }
  const bool usable = outcome == Term::kSolved || outcome == Term::kMaxIterations;
  if (!usable) return;
  details.objective = Objective();
  for (Eigen::Index t = 0; t < std::min(T, Nf); ++t) {
    du->segment(t * m, m) = V_.segment(t * m, m);
    if (augment_) du->segment(t * m, m) += X_.segment(t * lq_.nx + lq_.n, m);
  }
  if (outcome == Term::kSolved) {
    prev_ll_ = ll_;
    prev_lu_ = lu_;
    have_start_ = true;
  }
}

// Sizes with fixed-size kernels: (n + nw, m, p) of the benchmark's
// (20, 2) plant without and with rate bounds and of a small test plant;
// everything else runs the dynamic-size kernels.
std::unique_ptr<IpmCore> MakeIpm(const NormOptimalOptions& options, const NormOptimalProblem& pr) {
  const auto& cs = pr.constraints;
  bool augment = false;
  for (Eigen::Index c = 0; c < pr.m; ++c) {
    augment = augment || Finite(cs.rate_min, c, true) || Finite(cs.rate_max, c, false);
  }
  const Eigen::Index nx = pr.n + (augment ? pr.m : 0);
  if (pr.m == 2 && pr.p == 2) {
    if (nx == 20) return std::make_unique<Ipm<20, 2, 2>>(options, pr, augment);
    if (nx == 22) return std::make_unique<Ipm<22, 2, 2>>(options, pr, augment);
  }
  return std::make_unique<Ipm<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>>(options, pr,
                                                                               augment);
}

class InteriorPointBackend final : public Backend {
 public:
  explicit InteriorPointBackend(const NormOptimalOptions& options) : options_(options) {}

  void Setup(const NormOptimalProblem& pr, NormOptimalSetupSummary* /*summary*/) override {
    core_ = MakeIpm(options_, pr);
  }
  void Solve(const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& e,
             const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd* du,
             NormOptimalSummary* summary) override {
    core_->Solve(u, e, y, du, summary);
  }
  void ResetWarmStart() override {
    if (core_) core_->ResetWarmStart();
  }

 private:
  NormOptimalOptions options_;
  std::unique_ptr<IpmCore> core_;
};

}  // namespace

std::unique_ptr<Backend> MakeInteriorPointBackend(const NormOptimalOptions& options) {
  return std::make_unique<InteriorPointBackend>(options);
}

}  // namespace ilc::design::internal
