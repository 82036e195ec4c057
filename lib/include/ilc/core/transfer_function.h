#pragma once
// SISO transfer functions and their conversion to and from state space.

#include <Eigen/Core>
#include <string>

#include "ilc/core/lti.h"

namespace ilc {

/// G(s) = (b_0 s^M + ... + b_M) / (a_0 s^N + ... + a_N) in continuous time
/// (sample_time == 0) or the same in z for a discrete system
/// (sample_time > 0, s). Coefficients in descending powers, as in
/// scipy.signal / MATLAB: numerator = [b_0, ..., b_M],
/// denominator = [a_0, ..., a_N].
struct TransferFunction {
  Eigen::VectorXd numerator;
  Eigen::VectorXd denominator;
  double sample_time = 0.0;  ///< s; 0 means continuous time

  bool IsDiscrete() const { return sample_time > 0.0; }
};

/// True if both polynomials are non-empty and finite, the denominator is
/// not identically zero and sample_time is finite and >= 0; otherwise
/// false with the reason in *why.
bool IsValid(const TransferFunction& tf, std::string* why = nullptr);

/// Degree of a polynomial in descending powers after dropping leading
/// coefficients equal to zero; -1 for the zero polynomial.
int PolynomialDegree(const Eigen::Ref<const Eigen::VectorXd>& coefficients);

/// Roots of a polynomial in descending powers (leading zeros dropped), by
/// the eigenvalues of its companion matrix (Eigen's PolynomialSolver), as
/// numpy.roots. Empty for constants. @throws std::invalid_argument for the
/// zero polynomial or non-finite coefficients.
Eigen::VectorXcd PolynomialRoots(const Eigen::Ref<const Eigen::VectorXd>& coefficients);

/// Monic polynomial prod_i (x - r_i) in descending powers (size r.size() + 1).
/// The imaginary parts are dropped, so r should be closed under conjugation.
Eigen::VectorXd PolynomialFromRoots(const Eigen::Ref<const Eigen::VectorXcd>& roots);

/// True if deg(numerator) <= deg(denominator).
bool IsProper(const TransferFunction& tf);
/// True if deg(numerator) < deg(denominator).
bool IsStrictlyProper(const TransferFunction& tf);

/// Controllable canonical realization, the same as scipy.signal.tf2ss.
/// With the denominator made monic (a_0 = 1) and the numerator padded to
/// N + 1 coefficients: A has first row [-a_1, ..., -a_N] and ones on the
/// subdiagonal, B = e_1, D = b_0, C = [b_1 - b_0 a_1, ..., b_N - b_0 a_N].
/// A constant (N = 0) gives a static gain.
/// @throws std::invalid_argument if tf is invalid or improper
///         (deg numerator > deg denominator: no state-space realization).
StateSpace ToStateSpace(const TransferFunction& tf);

/// Transfer function from input `input` to output `output` of sys, as
/// scipy.signal.ss2tf: denominator det(sI - A) (monic, degree n) and
/// numerator det(sI - A + B_j C_i) + (D_ij - 1) det(sI - A) (degree <= n,
/// n + 1 coefficients, leading zeros kept so that the degrees line up), the
/// determinants from the eigenvalues. No pole-zero cancellation.
/// @throws std::invalid_argument if the channel does not exist.
TransferFunction ToTransferFunction(const StateSpace& sys, Eigen::Index input = 0,
                                    Eigen::Index output = 0);

/// G evaluated at each frequency (Hz): s = j 2 pi f or z = exp(j 2 pi f Ts),
/// by Horner's rule. @throws std::invalid_argument at a pole.
Eigen::VectorXcd FrequencyResponse(const TransferFunction& tf,
                                   const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz);

/// Poles: roots of the denominator.
Eigen::VectorXcd Poles(const TransferFunction& tf);

/// Finite zeros: roots of the numerator. Empty for a constant numerator.
/// @throws std::invalid_argument for the zero numerator (every point is a zero).
Eigen::VectorXcd Zeros(const TransferFunction& tf);

}  // namespace ilc
