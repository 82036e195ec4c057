// Non-causal plant inversion: exact inverse of a minimum-phase model,
// ZPETC and stable inversion of non-minimum-phase ones.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include "eigen_compare.h"
#include "ilc/core/lti.h"
#include "ilc/core/transfer_function.h"
#include "ilc/design/zpetc.h"

namespace ilc::design {
namespace {

using ilc::testing::CompareMatrices;
using ilc::testing::Tolerance;

// Smooth signal at rest (value and derivatives zero) outside [k0, k1]:
// a sum of sines under a sin^4 window.
Eigen::VectorXd Bump(Eigen::Index n, Eigen::Index k0, Eigen::Index k1) {
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  for (Eigen::Index k = k0; k <= k1; ++k) {
    const double x = static_cast<double>(k - k0) / static_cast<double>(k1 - k0);
    const double window = std::pow(std::sin(std::numbers::pi * x), 4);
    u(k) = window * (1.0 + 0.5 * std::sin(9.0 * x) + 0.2 * std::cos(23.0 * x));
  }
  return u;
}

Eigen::VectorXd Respond(const TransferFunction& g, const Eigen::VectorXd& u) {
  return Simulate(ToStateSpace(g), u).col(0);
}

// G(z) = 0.3 (z - 0.5) / ((z - 0.9)(z^2 - 1.6 z + 0.65)), Ts = 0.01 s:
// minimum phase, relative degree 2.
TransferFunction MinimumPhaseModel() {
  TransferFunction g;
  g.numerator = 0.3 * Eigen::Vector2d(1.0, -0.5);
  Eigen::VectorXcd poles(3);
  poles << 0.9, std::complex<double>(0.8, 0.1), std::complex<double>(0.8, -0.1);
  g.denominator = PolynomialFromRoots(poles);
  g.sample_time = 0.01;
  return g;
}

// G(z) = 0.2 (z - 1.5)(z - 0.4) / ((z - 0.7)(z^2 - 1.2 z + 0.52)): a
// non-minimum-phase zero at z = 1.5, relative degree 1.
TransferFunction NonMinimumPhaseModel() {
  TransferFunction g;
  Eigen::VectorXcd zeros(2), poles(3);
  zeros << 1.5, 0.4;
  poles << 0.7, std::complex<double>(0.6, 0.4), std::complex<double>(0.6, -0.4);
  g.numerator = 0.2 * PolynomialFromRoots(zeros);
  g.denominator = PolynomialFromRoots(poles);
  g.sample_time = 0.01;
  return g;
}

TEST(ZpetcInverse, ExactInverseOfMinimumPhaseModelRecoversInput) {
  const TransferFunction g = MinimumPhaseModel();
  const Eigen::Index n = 600;
  const Eigen::VectorXd u = Bump(n, 50, 450);
  const Eigen::VectorXd y = Respond(g, u);
  PlantInverseOptions options;
  options.method = InversionMethod::kExact;
  options.extension = EndExtension::kHold;
  for (const PlantInverse& inverse :
       {PlantInverse::FromTransferFunction(g, options),
        PlantInverse::FromStateSpace(ToStateSpace(g), options)}) {
    EXPECT_EQ(inverse.relative_degree(), 2);
    EXPECT_EQ(inverse.preview(), 2);
    const Eigen::VectorXd u_hat = inverse.Apply(y);
    // Only the last `preview` samples need y beyond the trial.
    const Eigen::Index m = n - inverse.preview();
    EXPECT_TRUE(CompareMatrices(u_hat.head(m), u.head(m), 1e-9, Tolerance::kRelative));
  }
}

TEST(ZpetcInverse, ExactInverseRefusesNonMinimumPhaseZero) {
  PlantInverseOptions options;
  options.method = InversionMethod::kExact;
  try {
    PlantInverse::FromTransferFunction(NonMinimumPhaseModel(), options);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("(1.5,0)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("non-minimum phase"), std::string::npos) << e.what();
  }
}

TEST(ZpetcInverse, ZpetcHasZeroPhaseAndUnitDcGain) {
  const TransferFunction g = NonMinimumPhaseModel();
  const PlantInverse zpetc = PlantInverse::FromTransferFunction(g);
  ASSERT_EQ(zpetc.uncancelled_zeros().size(), 1);
  EXPECT_NEAR(zpetc.uncancelled_zeros()(0).real(), 1.5, 1e-12);
  EXPECT_EQ(zpetc.preview(), 2);  // relative degree 1 + one uncancelled zero

  Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(41, 0.0, 49.0);  // up to 0.98 Nyquist
  const Eigen::VectorXcd gf =
      FrequencyResponse(g, f).array() * zpetc.FrequencyResponse(f).array();
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    // Closed form |B_u(e^jw)|^2 / B_u(1)^2 with B_u(z) = z - 1.5.
    const double w = 2.0 * std::numbers::pi * f(i) * g.sample_time;
    const double expected = (1.0 + 2.25 - 3.0 * std::cos(w)) / 0.25;
    EXPECT_NEAR(gf(i).imag(), 0.0, 1e-9 * expected) << "f = " << f(i);
    EXPECT_NEAR(gf(i).real(), expected, 1e-9 * expected) << "f = " << f(i);
  }
  EXPECT_NEAR(gf(0).real(), 1.0, 1e-12);
}

TEST(ZpetcInverse, ZpetcInTimeDomainGivesZeroPhaseFir) {
  // G (F y) equals the non-causal FIR B_u(z) B_u(1/z) / B_u(1)^2 applied to y:
  // (-1.5 y[k+1] + 3.25 y[k] - 1.5 y[k-1]) / 0.25.
  const TransferFunction g = NonMinimumPhaseModel();
  const Eigen::Index n = 500;
  const Eigen::VectorXd y = Bump(n, 40, 420);
  PlantInverseOptions options;
  options.extension = EndExtension::kHold;
  const PlantInverse zpetc = PlantInverse::FromTransferFunction(g, options);
  const Eigen::VectorXd tracked = Respond(g, zpetc.Apply(y));
  Eigen::VectorXd expected(n - 2);
  for (Eigen::Index k = 1; k < n - 1; ++k) {
    expected(k - 1) = (-1.5 * y(k + 1) + 3.25 * y(k) - 1.5 * y(k - 1)) / 0.25;
  }
  EXPECT_TRUE(CompareMatrices(tracked.segment(1, n - 2), expected, 1e-10, Tolerance::kRelative));
}

TEST(ZpetcInverse, StableInversionRecoversInputAtRest) {
  const TransferFunction g = NonMinimumPhaseModel();
  const Eigen::Index n = 800;
  const Eigen::VectorXd u = Bump(n, 100, 500);  // y has decayed below 1e-16 by k = 799
  const Eigen::VectorXd y = Respond(g, u);
  PlantInverseOptions options;
  options.method = InversionMethod::kStableInversion;
  const PlantInverse inverse = PlantInverse::FromTransferFunction(g, options);
  EXPECT_EQ(inverse.preview(), 2);
  EXPECT_TRUE(CompareMatrices(inverse.Apply(y), u, 1e-10, Tolerance::kRelative));
  // The frequency response is the exact inverse.
  const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(11, 0.0, 45.0);
  const Eigen::VectorXcd gf =
      FrequencyResponse(g, f).array() * inverse.FrequencyResponse(f).array();
  EXPECT_TRUE(CompareMatrices(gf.real(), Eigen::VectorXd::Ones(11), 1e-10));
  EXPECT_TRUE(CompareMatrices(gf.imag(), Eigen::VectorXd::Zero(11), 1e-10));
}

TEST(ZpetcInverse, SamplingZeroOfTripleIntegratorIsLeftToZpetc) {
  // ZOH of 1/s^3: (Ts^3 / 6) (z^2 + 4 z + 1) / (z - 1)^3, zeros -2 -/+ sqrt(3).
  StateSpace triple;
  triple.A = Eigen::MatrixXd::Zero(3, 3);
  triple.A(0, 1) = 1.0;
  triple.A(1, 2) = 1.0;
  triple.B = Eigen::Vector3d(0.0, 0.0, 1.0);
  triple.C = Eigen::RowVector3d(1.0, 0.0, 0.0);
  triple.D = Eigen::MatrixXd::Zero(1, 1);
  const double ts = 1e-3;
  const StateSpace discrete = Discretize(triple, ts);
  const PlantInverse zpetc = PlantInverse::FromStateSpace(discrete);
  ASSERT_EQ(zpetc.uncancelled_zeros().size(), 1);
  ASSERT_EQ(zpetc.cancelled_zeros().size(), 1);
  EXPECT_NEAR(zpetc.uncancelled_zeros()(0).real(), -2.0 - std::sqrt(3.0), 1e-7);
  EXPECT_NEAR(zpetc.cancelled_zeros()(0).real(), -2.0 + std::sqrt(3.0), 1e-7);
  EXPECT_EQ(zpetc.preview(), 2);  // discrete relative degree 1 + one uncancelled zero
  // G F = |B_u|^2 / B_u(1)^2, B_u(z) = z - z_u: zero phase. Near z = 1 the
  // triple pole makes any evaluation ill-conditioned, so start at 1 Hz.
  Eigen::VectorXd f(4);
  f << 1.0, 10.0, 50.0, 400.0;
  const Eigen::VectorXcd gf =
      zpetc.ModelFrequencyResponse(f).array() * zpetc.FrequencyResponse(f).array();
  const double zu = zpetc.uncancelled_zeros()(0).real();
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    const double w = 2.0 * std::numbers::pi * f(i) * ts;
    const double expected = (1.0 + zu * zu - 2.0 * zu * std::cos(w)) / ((1.0 - zu) * (1.0 - zu));
    EXPECT_NEAR(gf(i).imag(), 0.0, 1e-9 * expected) << "f = " << f(i);
    EXPECT_NEAR(gf(i).real(), expected, 1e-9 * expected) << "f = " << f(i);
  }
}

TEST(ZpetcInverse, RefusesWhatItCannotInvert) {
  PlantInverseOptions stable;
  stable.method = InversionMethod::kStableInversion;
  Eigen::VectorXcd on_circle(1), at_one(1), poles(2);
  on_circle << -1.0;
  at_one << 1.0;
  poles << 0.5, 0.2;
  EXPECT_THROW(PlantInverse(on_circle, poles, 1.0, 0.01, stable), std::invalid_argument);
  try {
    PlantInverse(at_one, poles, 1.0, 0.01);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("z = 1 blocks DC"), std::string::npos) << e.what();
  }
  EXPECT_THROW(PlantInverse(poles, at_one, 1.0, 0.01), std::invalid_argument);  // improper
  EXPECT_THROW(PlantInverse(at_one, poles, 1.0, 0.0), std::invalid_argument);   // continuous
  PlantInverseOptions bad;
  bad.cancellable_zero_radius = 1.5;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_EQ(why, "cancellable_zero_radius = 1.5 must be in (0, 1]");
}

}  // namespace
}  // namespace ilc::design
