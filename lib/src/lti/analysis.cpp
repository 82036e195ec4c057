// Poles, invariant zeros, frequency response, stability and DC gain.
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>

#include "ilc/core/errors.h"
#include "ilc/core/lti.h"

namespace ilc {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

Eigen::Index NumericalRank(const Eigen::VectorXd& singular_values, double tol) {
  Eigen::Index r = 0;
  for (Eigen::Index i = 0; i < singular_values.size(); ++i) {
    if (singular_values(i) > tol) ++r;
  }
  return r;
}

struct Quadruple {
  Eigen::MatrixXd A, B, C, D;
};

// REDUCE of Emami-Naeini & Van Dooren (1982), section 4: orthogonal
// compressions of D and C that remove the infinite zeros at the "output
// side" while keeping the finite zeros. Returns false if the system has no
// finite zeros at all; otherwise s holds a smaller system with D of full
// row rank and the same finite zeros.
bool Reduce(Quadruple& s, double tol) {
  while (s.A.rows() > 0) {
    const Eigen::Index n = s.A.rows(), m = s.B.cols(), p = s.D.rows();
    Eigen::Index sigma = 0;
    if (p > 0 && m > 0) {
      // Row compression: U^T D has its sigma nonzero rows on top.
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(s.D, Eigen::ComputeFullU);
      sigma = NumericalRank(svd.singularValues(), tol);
      const Eigen::MatrixXd Ut = svd.matrixU().transpose();
      s.D = (Ut * s.D).eval();
      s.C = (Ut * s.C).eval();
    }
    if (sigma == p) return true;
    const Eigen::MatrixXd Ctilde = s.C.bottomRows(p - sigma);
    // Column compression: Ctilde V = [0, S] with S of full column rank rho.
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Ctilde, Eigen::ComputeFullV);
    const Eigen::Index rho = NumericalRank(svd.singularValues(), tol);
    const Eigen::Index nu = n - rho;
    if (rho == 0) {
      // The lower outputs are zero: drop them.
      s.C = s.C.topRows(sigma).eval();
      s.D = s.D.topRows(sigma).eval();
      return true;
    }
    if (nu == 0) return false;
    const Eigen::MatrixXd V = svd.matrixV().rowwise().reverse();
    Eigen::MatrixXd M(n + sigma, n + m);
    M.topLeftCorner(n, n) = V.transpose() * s.A * V;
    M.topRightCorner(n, m) = V.transpose() * s.B;
    M.bottomLeftCorner(sigma, n) = s.C.topRows(sigma) * V;
    M.bottomRightCorner(sigma, m) = s.D.topRows(sigma);
    s.A = M.topLeftCorner(nu, nu);
    s.B = M.block(0, n, nu, m);
    s.C = M.block(nu, 0, rho + sigma, nu);
    s.D = M.block(nu, n, rho + sigma, m);
  }
  return true;
}

std::complex<double> FrequencyPoint(const StateSpace& sys, double f) {
  const double w = 2.0 * std::numbers::pi * f;
  if (sys.IsDiscrete()) return std::polar(1.0, w * sys.sample_time);
  return {0.0, w};
}

}  // namespace

Eigen::VectorXcd Poles(const StateSpace& sys) {
  ValidateStateSpace(sys, "Poles");
  if (sys.states() == 0) return Eigen::VectorXcd();
  return Eigen::EigenSolver<Eigen::MatrixXd>(sys.A, false).eigenvalues();
}

Eigen::VectorXcd Zeros(const StateSpace& sys) {
  ValidateStateSpace(sys, "Zeros");
  if (sys.states() == 0) return Eigen::VectorXcd();
  const Eigen::Index n = sys.states(), m = sys.inputs(), p = sys.outputs();
  Eigen::MatrixXd S(n + p, n + m);
  S << sys.A, sys.B, sys.C, sys.D;
  // Entries near 1e300 are finite but their norm is not, and the SVDs
  // below would then work on NaN.
  ILC_CHECK_ARGUMENT(std::isfinite(S.norm()), "Zeros: the model's entries are too large (the norm ",
                     "of [A B; C D] overflows a double); rescale the model");
  const double tol = 10.0 * kEps * std::max(S.norm(), 1.0);

  Quadruple s{sys.A, sys.B, sys.C, sys.D};
  if (!Reduce(s, tol)) return Eigen::VectorXcd();
  // The dual system removes the infinite zeros at the input side.
  Quadruple t{s.A.transpose(), s.C.transpose(), s.B.transpose(), s.D.transpose()};
  if (!Reduce(t, tol)) return Eigen::VectorXcd();
  const Eigen::Index nf = t.A.rows(), mf = t.B.cols();
  if (nf == 0) return Eigen::VectorXcd();

  // Column compression [C D] W = [0 Df]; the finite zeros are the
  // eigenvalues of the regular pencil (([A B] W)_11, ([I 0] W)_11).
  // No outputs left ([C D] of zero rows, e.g. B = C = D = 0): rank 0, so
  // no finite zeros (and no SVD of an empty matrix, which reads past it).
  if (t.C.rows() == 0) return Eigen::VectorXcd();
  Eigen::MatrixXd CD(t.C.rows(), nf + mf);
  CD << t.C, t.D;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(CD, Eigen::ComputeFullV);
  if (NumericalRank(svd.singularValues(), tol) == 0) return Eigen::VectorXcd();
  const Eigen::MatrixXd W = svd.matrixV().rowwise().reverse();
  Eigen::MatrixXd AB(nf, nf + mf), I0 = Eigen::MatrixXd::Zero(nf, nf + mf);
  AB << t.A, t.B;
  I0.leftCols(nf).setIdentity();
  const Eigen::MatrixXd Af = (AB * W).leftCols(nf);
  const Eigen::MatrixXd Bf = (I0 * W).leftCols(nf);
  const Eigen::GeneralizedEigenSolver<Eigen::MatrixXd> qz(Af, Bf, false);
  ILC_CHECK_ARGUMENT(qz.info() == Eigen::Success, "Zeros: the QZ iteration did not converge");
  const Eigen::VectorXcd alphas = qz.alphas();
  const Eigen::VectorXd betas = qz.betas();
  Eigen::VectorXcd z(nf);
  Eigen::Index count = 0;
  const double scale = std::max(Af.norm(), 1.0);
  for (Eigen::Index i = 0; i < nf; ++i) {
    // The reduced pencil is regular with Bf invertible; guard against
    // round-off anyway and drop eigenvalues at infinity.
    if (std::abs(betas(i)) * scale > 1e3 * kEps * std::abs(alphas(i))) {
      z(count++) = alphas(i) / betas(i);
    }
  }
  z.conservativeResize(count);
  // Make conjugate pairs exact (QZ returns them up to round-off).
  for (Eigen::Index i = 0; i + 1 < count; ++i) {
    if (z(i).imag() != 0.0 &&
        std::abs(z(i + 1) - std::conj(z(i))) <= 1e-8 * std::max(1.0, std::abs(z(i)))) {
      const std::complex<double> c(0.5 * (z(i).real() + z(i + 1).real()),
                                   0.5 * (z(i).imag() - z(i + 1).imag()));
      z(i) = c;
      z(i + 1) = std::conj(c);
      ++i;
    }
  }
  return z;
}

std::vector<Eigen::MatrixXcd> FrequencyResponse(
    const StateSpace& sys, const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz) {
  ValidateStateSpace(sys, "FrequencyResponse");
  const Eigen::Index n = sys.states();
  const Eigen::MatrixXcd A = sys.A.cast<std::complex<double>>();
  const Eigen::MatrixXcd B = sys.B.cast<std::complex<double>>();
  const Eigen::MatrixXcd C = sys.C.cast<std::complex<double>>();
  const Eigen::MatrixXcd D = sys.D.cast<std::complex<double>>();
  std::vector<Eigen::MatrixXcd> G;
  G.reserve(static_cast<std::size_t>(frequencies_hz.size()));
  Eigen::MatrixXcd sIA(n, n);
  Eigen::PartialPivLU<Eigen::MatrixXcd> lu(n);
  for (Eigen::Index i = 0; i < frequencies_hz.size(); ++i) {
    const double f = frequencies_hz(i);
    ILC_CHECK_ARGUMENT(std::isfinite(f), "FrequencyResponse: frequency ", i, " is ", f,
                       ", expected a finite value (Hz)");
    if (n == 0) {
      G.push_back(D);
      continue;
    }
    const std::complex<double> s = FrequencyPoint(sys, f);
    sIA = -A;
    sIA.diagonal().array() += s;
    lu.compute(sIA);
    Eigen::MatrixXcd Gi = D;
    Gi.noalias() += C * lu.solve(B);
    ILC_CHECK_ARGUMENT(lu.rcond() > kEps && Gi.allFinite(), "FrequencyResponse: frequency ", f,
                       " Hz (", (sys.IsDiscrete() ? "z = " : "s = "), s.real(),
                       (s.imag() < 0 ? " - " : " + "), std::abs(s.imag()),
                       "j) is a pole of the system; the response is unbounded there");
    G.push_back(std::move(Gi));
  }
  return G;
}

bool IsStable(const StateSpace& sys, double margin) {
  ValidateStateSpace(sys, "IsStable");
  ILC_CHECK_ARGUMENT(std::isfinite(margin) && margin >= 0.0, "IsStable: margin = ", margin,
                     ", expected a finite value >= 0");
  const Eigen::VectorXcd p = Poles(sys);
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const bool ok = sys.IsDiscrete() ? std::abs(p(i)) < 1.0 - margin : p(i).real() < -margin;
    if (!ok) return false;
  }
  return true;
}

Eigen::MatrixXd DcGain(const StateSpace& sys) {
  ValidateStateSpace(sys, "DcGain");
  const Eigen::Index n = sys.states();
  if (n == 0) return sys.D;
  // Continuous: G(0) = D + C (0 I - A)^-1 B; discrete: G(1) = D + C (I - A)^-1 B.
  Eigen::MatrixXd M = -sys.A;
  if (sys.IsDiscrete()) M.diagonal().array() += 1.0;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(M);
  lu.setThreshold(1e3 * kEps);
  ILC_CHECK_ARGUMENT(lu.isInvertible(), "DcGain: the system has a pole at ",
                     (sys.IsDiscrete() ? "z = 1" : "s = 0"),
                     " (e.g. an integrator), so its DC gain is infinite");
  return sys.D + sys.C * lu.solve(sys.B);
}

}  // namespace ilc
