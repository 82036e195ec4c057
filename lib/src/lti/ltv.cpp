// Discrete linear time-varying models: validation, simulation, lifting.
#include "ilc/core/ltv.h"

#include <cmath>

#include "ilc/core/errors.h"

namespace ilc {
namespace {

using ::ilc::internal::Fail;

// Checks that every matrix of seq is rows x cols and finite.
bool CheckSequence(const std::vector<Eigen::MatrixXd>& seq, const char* name, Eigen::Index rows,
                   Eigen::Index cols, std::string* why) {
  for (std::size_t k = 0; k < seq.size(); ++k) {
    const Eigen::MatrixXd& M = seq[k];
    if (M.rows() != rows || M.cols() != cols) {
      return Fail(why, internal::Concat(name, "[", k, "] is ", M.rows(), "x", M.cols(),
                                        ", expected ", rows, "x", cols));
    }
    if (!M.allFinite()) {
      return Fail(why, internal::Concat(name, "[", k, "] has a non-finite entry"));
    }
  }
  return true;
}

}  // namespace

bool IsValid(const LinearTimeVarying& sys, std::string* why) {
  const std::size_t N = sys.A.size();
  if (N == 0) return Fail(why, "the horizon is empty, expected at least one sample of A, B, C, D");
  if (sys.B.size() != N || sys.C.size() != N || sys.D.size() != N) {
    return Fail(
        why, internal::Concat("sequence lengths differ: A has ", N, ", B ", sys.B.size(), ", C ",
                              sys.C.size(), ", D ", sys.D.size(), " samples; expected all equal"));
  }
  if (!(std::isfinite(sys.sample_time) && sys.sample_time > 0.0)) {
    return Fail(why, internal::Concat("sample_time = ", sys.sample_time,
                                      ", expected a finite value > 0 (s)"));
  }
  const Eigen::Index n = sys.A[0].rows(), m = sys.B[0].cols(), p = sys.C[0].rows();
  return CheckSequence(sys.A, "A", n, n, why) && CheckSequence(sys.B, "B", n, m, why) &&
         CheckSequence(sys.C, "C", p, n, why) && CheckSequence(sys.D, "D", p, m, why);
}

void ValidateLinearTimeVarying(const LinearTimeVarying& sys, const std::string& name) {
  std::string why;
  ILC_CHECK_ARGUMENT(IsValid(sys, &why), name, ": ", why);
}

LinearTimeVarying ToLinearTimeVarying(const StateSpace& sys, Eigen::Index samples) {
  ValidateStateSpace(sys, "ToLinearTimeVarying");
  ILC_CHECK_ARGUMENT(sys.IsDiscrete(),
                     "ToLinearTimeVarying: the system must be discrete (sample_time > 0)");
  ILC_CHECK_ARGUMENT(samples >= 1, "ToLinearTimeVarying: samples = ", samples,
                     ", expected at least 1");
  const auto N = static_cast<std::size_t>(samples);
  LinearTimeVarying ltv;
  ltv.A.assign(N, sys.A);
  ltv.B.assign(N, sys.B);
  ltv.C.assign(N, sys.C);
  ltv.D.assign(N, sys.D);
  ltv.sample_time = sys.sample_time;
  return ltv;
}

StateSpace SampleAt(const LinearTimeVarying& sys, Eigen::Index k) {
  ValidateLinearTimeVarying(sys, "SampleAt");
  ILC_CHECK_ARGUMENT(k >= 0 && k < sys.samples(), "SampleAt: sample ", k,
                     " is outside the horizon 0..", sys.samples() - 1);
  const auto i = static_cast<std::size_t>(k);
  StateSpace s;
  s.A = sys.A[i];
  s.B = sys.B[i];
  s.C = sys.C[i];
  s.D = sys.D[i];
  s.sample_time = sys.sample_time;
  return s;
}

Eigen::MatrixXd Simulate(const LinearTimeVarying& sys, const Eigen::Ref<const Eigen::MatrixXd>& u,
                         const Eigen::Ref<const Eigen::VectorXd>& x0, Eigen::VectorXd* x_final) {
  ValidateLinearTimeVarying(sys, "Simulate");
  const Eigen::Index N = sys.samples(), n = sys.states(), m = sys.inputs(), p = sys.outputs();
  ILC_CHECK_ARGUMENT(u.rows() == N && u.cols() == m, "Simulate: u is ", u.rows(), "x", u.cols(),
                     ", expected ", N, "x", m, " (one row per sample of the horizon)");
  ILC_CHECK_ARGUMENT(x0.size() == 0 || x0.size() == n, "Simulate: x0 has ", x0.size(),
                     " entries, expected ", n, " (the number of states) or none");
  Eigen::VectorXd x = x0.size() == 0 ? Eigen::VectorXd::Zero(n) : Eigen::VectorXd(x0);
  Eigen::VectorXd x_next(n), uk(m), yk(p);
  Eigen::MatrixXd y(N, p);
  for (Eigen::Index k = 0; k < N; ++k) {
    const auto i = static_cast<std::size_t>(k);
    uk = u.row(k).transpose();
    yk.noalias() = sys.C[i] * x;
    yk.noalias() += sys.D[i] * uk;
    y.row(k) = yk.transpose();
    x_next.noalias() = sys.A[i] * x;
    x_next.noalias() += sys.B[i] * uk;
    x.swap(x_next);
  }
  if (x_final != nullptr) *x_final = x;
  return y;
}

LiftedMaps Lift(const LinearTimeVarying& sys) {
  ValidateLinearTimeVarying(sys, "Lift");
  const Eigen::Index N = sys.samples(), n = sys.states(), m = sys.inputs(), p = sys.outputs();
  LiftedMaps maps;
  maps.G = Eigen::MatrixXd::Zero(N * p, N * m);
  maps.O.resize(N * p, n);
  // Column block j: the state response to u[j] is X = B_j at k = j + 1 and
  // X <- A_k X afterwards; the free response from x0 is Phi(k, 0).
  Eigen::MatrixXd X(n, m), X_next(n, m);
  for (Eigen::Index j = 0; j < N; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    maps.G.block(j * p, j * m, p, m) = sys.D[jj];
    X = sys.B[jj];
    for (Eigen::Index k = j + 1; k < N; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      maps.G.block(k * p, j * m, p, m).noalias() = sys.C[kk] * X;
      if (k + 1 < N) {
        X_next.noalias() = sys.A[kk] * X;
        X.swap(X_next);
      }
    }
  }
  Eigen::MatrixXd Phi = Eigen::MatrixXd::Identity(n, n), Phi_next(n, n);
  for (Eigen::Index k = 0; k < N; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    maps.O.middleRows(k * p, p).noalias() = sys.C[kk] * Phi;
    Phi_next.noalias() = sys.A[kk] * Phi;
    Phi.swap(Phi_next);
  }
  return maps;
}

}  // namespace ilc
