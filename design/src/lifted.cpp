#include "ilc/design/lifted.h"

#include <cmath>
#include <limits>
#include <utility>

#include "ilc/core/errors.h"
#include "stage_buffer.h"

namespace ilc::design {

struct LiftedSystem::Storage {
  internal::StageBuffer ab, cd;
};

namespace {

void CheckModelSizes(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C,
                     const Eigen::MatrixXd& D, Eigen::Index n, Eigen::Index m, Eigen::Index p,
                     const char* where) {
  ILC_CHECK_ARGUMENT(A.rows() == n && A.cols() == n, where, ": A must be ", n, "x", n, ", got ",
                     A.rows(), "x", A.cols());
  ILC_CHECK_ARGUMENT(B.rows() == n && B.cols() == m, where, ": B must be ", n, "x", m, ", got ",
                     B.rows(), "x", B.cols());
  ILC_CHECK_ARGUMENT(C.rows() == p && C.cols() == n, where, ": C must be ", p, "x", n, ", got ",
                     C.rows(), "x", C.cols());
  ILC_CHECK_ARGUMENT(D.rows() == p && D.cols() == m, where, ": D must be ", p, "x", m, ", got ",
                     D.rows(), "x", D.cols());
  ILC_CHECK_ARGUMENT(A.allFinite() && B.allFinite() && C.allFinite() && D.allFinite(), where,
                     ": the model holds NaN or infinite entries");
}

}  // namespace

bool LiftedSystemOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& message) {
    if (why != nullptr) *why = message;
    return false;
  };
  if (input_delay < 0) {
    return fail("input_delay must be >= 0, got " + std::to_string(input_delay));
  }
  if (relative_degree < -1) {
    return fail("relative_degree must be -1 (detect) or >= 0, got " +
                std::to_string(relative_degree));
  }
  if (!(zero_tolerance > 0.0 && zero_tolerance < 1.0)) {
    return fail("zero_tolerance must lie in (0, 1), got " + std::to_string(zero_tolerance));
  }
  return true;
}

LiftedSystem::LiftedSystem(const StateSpace& model, Eigen::Index samples,
                           const LiftedSystemOptions& options) {
  ILC_CHECK_ARGUMENT(model.IsDiscrete(),
                     "LiftedSystem: the model must be discrete (sample_time > 0), got sample_time ",
                     model.sample_time, "; discretise it first");
  ILC_CHECK_ARGUMENT(samples >= 1, "LiftedSystem: samples must be >= 1, got ", samples);
  const Eigen::Index n = model.A.rows(), m = model.B.cols(), p = model.C.rows();
  ILC_CHECK_ARGUMENT(n >= 1 && m >= 1 && p >= 1, "LiftedSystem: the model needs at least one ",
                     "state, input and output, got n=", n, " m=", m, " p=", p);
  CheckModelSizes(model.A, model.B, model.C, model.D, n, m, p, "LiftedSystem");
  Storage& storage = Store(1, n, m, p);
  Eigen::Map<Eigen::MatrixXd>(storage.ab.data(), n, n + m) << model.A, model.B;
  Eigen::Map<Eigen::MatrixXd>(storage.cd.data(), p, n + m) << model.C, model.D;
  samples_ = samples;
  sample_time_ = model.sample_time;
  Initialise(options);
}

LiftedSystem::LiftedSystem(LtvSystem model, const LiftedSystemOptions& options) {
  const Eigen::Index N = model.samples();
  ILC_CHECK_ARGUMENT(N >= 1, "LiftedSystem: the LTV model has no samples");
  ILC_CHECK_ARGUMENT(model.B.size() == model.A.size() && model.C.size() == model.A.size() &&
                         model.D.size() == model.A.size(),
                     "LiftedSystem: the LTV model needs as many B, C, D as A (", model.A.size(),
                     "), got ", model.B.size(), ", ", model.C.size(), ", ", model.D.size());
  ILC_CHECK_ARGUMENT(model.sample_time > 0.0, "LiftedSystem: the LTV model must be discrete ",
                     "(sample_time > 0), got ", model.sample_time);
  const Eigen::Index n = model.states(), m = model.inputs(), p = model.outputs();
  ILC_CHECK_ARGUMENT(n >= 1 && m >= 1 && p >= 1, "LiftedSystem: the model needs at least one ",
                     "state, input and output, got n=", n, " m=", m, " p=", p);
  for (Eigen::Index k = 0; k < N; ++k) {
    const auto i = static_cast<std::size_t>(k);
    CheckModelSizes(model.A[i], model.B[i], model.C[i], model.D[i], n, m, p,
                    ::ilc::internal::Concat("LiftedSystem: LTV sample ", k).c_str());
  }
  Storage& storage = Store(N, n, m, p);
  Eigen::Map<Eigen::MatrixXd> AB(storage.ab.data(), n, N * (n + m));
  Eigen::Map<Eigen::MatrixXd> CD(storage.cd.data(), p, N * (n + m));
  for (Eigen::Index k = 0; k < N; ++k) {
    const auto i = static_cast<std::size_t>(k);
    AB.middleCols(k * (n + m), n) = model.A[i];
    AB.middleCols(k * (n + m) + n, m) = model.B[i];
    CD.middleCols(k * (n + m), n) = model.C[i];
    CD.middleCols(k * (n + m) + n, m) = model.D[i];
    // The caller's copy is not needed any more: release it as we go, so
    // that the model is held about once, not twice.
    model.A[i] = Eigen::MatrixXd();
    model.B[i] = Eigen::MatrixXd();
    model.C[i] = Eigen::MatrixXd();
    model.D[i] = Eigen::MatrixXd();
  }
  samples_ = N;
  sample_time_ = model.sample_time;
  Initialise(options);
}

LiftedSystem::Storage& LiftedSystem::Store(Eigen::Index slots, Eigen::Index n, Eigen::Index m,
                                           Eigen::Index p) {
  auto storage = std::make_shared<Storage>();
  storage->ab.Allocate(static_cast<std::size_t>(slots * n * (n + m)));
  storage->cd.Allocate(static_cast<std::size_t>(slots * p * (n + m)));
  Storage& written = *storage;
  ab_ = storage->ab.data();
  cd_ = storage->cd.data();
  model_ = std::move(storage);
  slots_ = slots;
  n_ = n;
  m_ = m;
  p_ = p;
  return written;
}

void LiftedSystem::Initialise(const LiftedSystemOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "LiftedSystemOptions: ", why);
  input_delay_ = options.input_delay;
  ILC_CHECK_ARGUMENT(input_delay_ < samples_, "LiftedSystem: input_delay (", input_delay_,
                     ") must be smaller than the number of samples (", samples_, ")");
  const double tol = options.zero_tolerance;
  // Relative degree: the smallest lag j with a non-zero block H(l + j, l),
  // over all input times l whose effect falls inside the trial.
  const Eigen::Index last_input =
      samples_ - 1 - input_delay_;  // model time of the last useful input
  Eigen::Index best = std::numeric_limits<Eigen::Index>::max();
  Eigen::MatrixXd M;
  const Eigen::Index lti_limit = states();  // Cayley-Hamilton: lags beyond n add nothing
  const Eigen::Index time_steps = IsTimeInvariant() ? 1 : last_input + 1;
  for (Eigen::Index t = 0; t < time_steps && best > 0; ++t) {
    const Eigen::Index l = input_delay_ + t;  // model time at which the input acts
    const MatrixMap Bl = B(l);
    const double nb = Bl.norm();
    if (D(l).cwiseAbs().maxCoeff() > tol * (D(l).norm() + C(l).norm() * nb)) {
      best = 0;
      break;
    }
    M = Bl;
    double scale = nb;
    for (Eigen::Index j = 1; j < best && l + j < samples_; ++j) {
      if (IsTimeInvariant() && j > lti_limit) break;
      const MatrixMap Cj = C(l + j);
      if ((Cj * M).cwiseAbs().maxCoeff() > tol * Cj.norm() * scale) {
        best = j;
        break;
      }
      const MatrixMap Aj = A(l + j);
      M = Aj * M;
      scale *= Aj.norm();
    }
  }
  ILC_CHECK_ARGUMENT(
      best != std::numeric_limits<Eigen::Index>::max() && input_delay_ + best < samples_,
      "LiftedSystem: no output of the ", samples_, "-sample trial depends on the ",
      "input (all Markov parameters vanish within the trial, input_delay ", input_delay_,
      "); check B, C, D");
  const int detected = static_cast<int>(best);
  if (options.relative_degree >= 0) {
    ILC_CHECK_ARGUMENT(options.relative_degree <= detected, "LiftedSystemOptions: relative_degree ",
                       options.relative_degree, " exceeds the detected relative degree ", detected,
                       " (a non-zero Markov parameter would be ignored)");
    relative_degree_ = options.relative_degree;
  } else {
    relative_degree_ = detected;
  }
}

void LiftedSystem::Apply(const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::VectorXd* y) const {
  const Eigen::Index N = samples_, n = states(), m = inputs(), p = outputs();
  ILC_CHECK_ARGUMENT(u.size() == N * m, "LiftedSystem::Apply: u must have N m = ", N * m,
                     " entries, got ", u.size());
  ILC_CHECK_ARGUMENT(y != nullptr, "LiftedSystem::Apply: y is null");
  y->setZero(N * p);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n), x_next(n);
  for (Eigen::Index k = input_delay_; k < N; ++k) {
    const auto uk = u.segment((k - input_delay_) * m, m);
    y->segment(k * p, p).noalias() = C(k) * x;
    y->segment(k * p, p).noalias() += D(k) * uk;
    x_next.noalias() = A(k) * x;
    x_next.noalias() += B(k) * uk;
    x = x_next;
  }
}

void LiftedSystem::ApplyTranspose(const Eigen::Ref<const Eigen::VectorXd>& y,
                                  Eigen::VectorXd* u) const {
  const Eigen::Index N = samples_, n = states(), m = inputs(), p = outputs();
  ILC_CHECK_ARGUMENT(y.size() == N * p, "LiftedSystem::ApplyTranspose: y must have N p = ", N * p,
                     " entries, got ", y.size());
  ILC_CHECK_ARGUMENT(u != nullptr, "LiftedSystem::ApplyTranspose: u is null");
  u->setZero(N * m);
  // Adjoint: lambda[k] = C_k^T y[k] + A_k^T lambda[k+1], (G^T y) at the input
  // acting at k is D_k^T y[k] + B_k^T lambda[k+1].
  Eigen::VectorXd lambda = Eigen::VectorXd::Zero(n), lambda_prev(n);
  for (Eigen::Index k = N - 1; k >= input_delay_; --k) {
    const auto yk = y.segment(k * p, p);
    auto uk = u->segment((k - input_delay_) * m, m);
    uk.noalias() = D(k).transpose() * yk;
    uk.noalias() += B(k).transpose() * lambda;
    lambda_prev.noalias() = C(k).transpose() * yk;
    lambda_prev.noalias() += A(k).transpose() * lambda;
    lambda = lambda_prev;
  }
}

Eigen::MatrixXd LiftedSystem::Block(Eigen::Index k, Eigen::Index i) const {
  ILC_CHECK_ARGUMENT(k >= 0 && k < samples_ && i >= 0 && i < samples_,
                     "LiftedSystem::Block: indices must lie in [0, ", samples_, "), got (", k, ", ",
                     i, ")");
  const Eigen::Index l = i + input_delay_;
  if (k < l) return Eigen::MatrixXd::Zero(outputs(), inputs());
  if (k == l) return D(l);
  Eigen::MatrixXd M = B(l);
  for (Eigen::Index t = l + 1; t < k; ++t) M = A(t) * M;
  return C(k) * M;
}

Eigen::MatrixXd LiftedSystem::Dense(Eigen::Index max_entries) const {
  const Eigen::Index N = samples_, m = inputs(), p = outputs();
  const double entries = static_cast<double>(N * p) * static_cast<double>(N * m);
  ILC_CHECK_ARGUMENT(entries <= static_cast<double>(max_entries), "LiftedSystem::Dense: G would ",
                     "have ", N * p, "x", N * m, " entries, more than max_entries = ", max_entries,
                     "; use Apply/ApplyTranspose or a sparse design for long trials");
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(N * p, N * m);
  Eigen::MatrixXd M, M_next;
  for (Eigen::Index i = 0; i + input_delay_ < N; ++i) {
    const Eigen::Index l = i + input_delay_;
    G.block(l * p, i * m, p, m) = D(l);
    M = B(l);
    for (Eigen::Index k = l + 1; k < N; ++k) {
      G.block(k * p, i * m, p, m).noalias() = C(k) * M;
      M_next.noalias() = A(k) * M;
      M = M_next;
    }
  }
  return G;
}

}  // namespace ilc::design
