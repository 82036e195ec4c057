// SISO transfer functions: polynomials, tf <-> ss, evaluation.
#include "ilc/core/transfer_function.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <complex>
#include <numbers>
#include <unsupported/Eigen/Polynomials>

#include "ilc/core/errors.h"

namespace ilc {
namespace {

void ValidateTransferFunction(const TransferFunction& tf, const char* name) {
  std::string why;
  ILC_CHECK_ARGUMENT(IsValid(tf, &why), name, ": ", why);
}

// Coefficients from the first nonzero one on.
Eigen::VectorXd Trimmed(const Eigen::Ref<const Eigen::VectorXd>& c) {
  const int degree = PolynomialDegree(c);
  if (degree < 0) return Eigen::VectorXd();
  return c.tail(degree + 1);
}

std::complex<double> Horner(const Eigen::VectorXd& c, std::complex<double> x) {
  std::complex<double> value = 0.0;
  for (Eigen::Index i = 0; i < c.size(); ++i) value = value * x + c(i);
  return value;
}

}  // namespace

bool IsValid(const TransferFunction& tf, std::string* why) {
  auto fail = [why](const std::string& message) {
    if (why != nullptr) *why = message;
    return false;
  };
  if (tf.numerator.size() == 0)
    return fail("numerator is empty, expected at least one coefficient");
  if (tf.denominator.size() == 0) {
    return fail("denominator is empty, expected at least one coefficient");
  }
  if (!tf.numerator.allFinite()) return fail("numerator has a non-finite coefficient");
  if (!tf.denominator.allFinite()) return fail("denominator has a non-finite coefficient");
  if (PolynomialDegree(tf.denominator) < 0) return fail("denominator is identically zero");
  if (!std::isfinite(tf.sample_time) || tf.sample_time < 0.0) {
    return fail(internal::Concat("sample_time = ", tf.sample_time,
                                 ", expected 0 (continuous) or a finite positive value"));
  }
  return true;
}

int PolynomialDegree(const Eigen::Ref<const Eigen::VectorXd>& coefficients) {
  for (Eigen::Index i = 0; i < coefficients.size(); ++i) {
    if (coefficients(i) != 0.0) return static_cast<int>(coefficients.size() - 1 - i);
  }
  return -1;
}

Eigen::VectorXcd PolynomialRoots(const Eigen::Ref<const Eigen::VectorXd>& coefficients) {
  ILC_CHECK_ARGUMENT(coefficients.allFinite(), "PolynomialRoots: a coefficient is not finite");
  const Eigen::VectorXd c = Trimmed(coefficients);
  ILC_CHECK_ARGUMENT(c.size() > 0, "PolynomialRoots: the zero polynomial has no isolated roots");
  if (c.size() == 1) return Eigen::VectorXcd();
  // Eigen's solver takes ascending powers.
  const Eigen::VectorXd ascending = c.reverse();
  Eigen::PolynomialSolver<double, Eigen::Dynamic> solver(ascending);
  return solver.roots();
}

Eigen::VectorXd PolynomialFromRoots(const Eigen::Ref<const Eigen::VectorXcd>& roots) {
  const Eigen::Index n = roots.size();
  Eigen::VectorXcd c = Eigen::VectorXcd::Zero(n + 1);
  c(0) = 1.0;
  // Multiply by (x - r_k) one root at a time; c holds descending powers.
  for (Eigen::Index k = 0; k < n; ++k) {
    for (Eigen::Index i = k + 1; i >= 1; --i) c(i) -= roots(k) * c(i - 1);
  }
  return c.real();
}

bool IsProper(const TransferFunction& tf) {
  return PolynomialDegree(tf.numerator) <= PolynomialDegree(tf.denominator);
}

bool IsStrictlyProper(const TransferFunction& tf) {
  return PolynomialDegree(tf.numerator) < PolynomialDegree(tf.denominator);
}

StateSpace ToStateSpace(const TransferFunction& tf) {
  ValidateTransferFunction(tf, "ToStateSpace");
  const int dn = PolynomialDegree(tf.numerator), dd = PolynomialDegree(tf.denominator);
  ILC_CHECK_ARGUMENT(dn <= dd, "ToStateSpace: improper transfer function (numerator degree ", dn,
                     " > denominator degree ", dd, "); it has no state-space realization");
  const Eigen::VectorXd den = Trimmed(tf.denominator) / Trimmed(tf.denominator)(0);
  const Eigen::Index N = dd;
  Eigen::VectorXd num = Eigen::VectorXd::Zero(N + 1);
  if (dn >= 0) num.tail(dn + 1) = Trimmed(tf.numerator) / Trimmed(tf.denominator)(0);
  StateSpace sys;
  sys.sample_time = tf.sample_time;
  sys.A = Eigen::MatrixXd::Zero(N, N);
  if (N > 0) {
    sys.A.row(0) = -den.tail(N).transpose();
    sys.A.bottomLeftCorner(N - 1, N - 1).setIdentity();
  }
  sys.B = Eigen::MatrixXd::Zero(N, 1);
  if (N > 0) sys.B(0, 0) = 1.0;
  sys.C.resize(1, N);
  sys.C.row(0) = (num.tail(N) - num(0) * den.tail(N)).transpose();
  sys.D = Eigen::MatrixXd::Constant(1, 1, num(0));
  return sys;
}

TransferFunction ToTransferFunction(const StateSpace& sys, Eigen::Index input,
                                    Eigen::Index output) {
  ValidateStateSpace(sys, "ToTransferFunction");
  ILC_CHECK_ARGUMENT(input >= 0 && input < sys.inputs() && output >= 0 && output < sys.outputs(),
                     "ToTransferFunction: channel (output ", output, ", input ", input,
                     ") does not exist; the system has ", sys.outputs(), " outputs and ",
                     sys.inputs(), " inputs");
  TransferFunction tf;
  tf.sample_time = sys.sample_time;
  const double d = sys.D(output, input);
  if (sys.states() == 0) {
    tf.numerator = Eigen::VectorXd::Constant(1, d);
    tf.denominator = Eigen::VectorXd::Ones(1);
    return tf;
  }
  const auto eig = [](const Eigen::MatrixXd& M) {
    return Eigen::EigenSolver<Eigen::MatrixXd>(M, false).eigenvalues();
  };
  // det(sI - A + b c) = det(sI - A) (1 + c (sI - A)^-1 b), hence the numerator.
  tf.denominator = PolynomialFromRoots(eig(sys.A));
  const Eigen::MatrixXd Abc = sys.A - sys.B.col(input) * sys.C.row(output);
  tf.numerator = PolynomialFromRoots(eig(Abc)) + (d - 1.0) * tf.denominator;
  return tf;
}

Eigen::VectorXcd FrequencyResponse(const TransferFunction& tf,
                                   const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz) {
  ValidateTransferFunction(tf, "FrequencyResponse");
  Eigen::VectorXcd G(frequencies_hz.size());
  for (Eigen::Index i = 0; i < frequencies_hz.size(); ++i) {
    const double f = frequencies_hz(i);
    ILC_CHECK_ARGUMENT(std::isfinite(f), "FrequencyResponse: frequency ", i, " is ", f,
                       ", expected a finite value (Hz)");
    const double w = 2.0 * std::numbers::pi * f;
    const std::complex<double> x =
        tf.IsDiscrete() ? std::polar(1.0, w * tf.sample_time) : std::complex<double>(0.0, w);
    const std::complex<double> den = Horner(tf.denominator, x);
    ILC_CHECK_ARGUMENT(den != 0.0, "FrequencyResponse: frequency ", f,
                       " Hz is a pole of the transfer function");
    G(i) = Horner(tf.numerator, x) / den;
  }
  return G;
}

Eigen::VectorXcd Poles(const TransferFunction& tf) {
  ValidateTransferFunction(tf, "Poles");
  return PolynomialRoots(tf.denominator);
}

Eigen::VectorXcd Zeros(const TransferFunction& tf) {
  ValidateTransferFunction(tf, "Zeros");
  ILC_CHECK_ARGUMENT(PolynomialDegree(tf.numerator) >= 0,
                     "Zeros: the numerator is identically zero, so every point is a zero");
  return PolynomialRoots(tf.numerator);
}

}  // namespace ilc
