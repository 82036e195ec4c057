// ilc::core LTI functions against closed forms and analytic properties, and
// the messages for misuse.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include "eigen_compare.h"
#include "ilc/core/lti.h"
#include "ilc/core/transfer_function.h"

namespace ilc {
namespace {

using ::ilc::testing::CompareMatrices;
using ::testing::HasSubstr;

constexpr double kPi = std::numbers::pi;

// K / (tau s + 1)
StateSpace FirstOrderLag(double K, double tau) {
  StateSpace sys;
  sys.A = Eigen::MatrixXd::Constant(1, 1, -1.0 / tau);
  sys.B = Eigen::MatrixXd::Constant(1, 1, K / tau);
  sys.C = Eigen::MatrixXd::Ones(1, 1);
  sys.D = Eigen::MatrixXd::Zero(1, 1);
  return sys;
}

// k / s, or in discrete time k / (z - 1) (forward Euler, x[k+1] = x[k] + k u[k]).
StateSpace Integrator(double k, double sample_time = 0.0) {
  StateSpace sys;
  sys.A = Eigen::MatrixXd::Constant(1, 1, sample_time > 0.0 ? 1.0 : 0.0);
  sys.B = Eigen::MatrixXd::Constant(1, 1, k);
  sys.C = Eigen::MatrixXd::Ones(1, 1);
  sys.D = Eigen::MatrixXd::Zero(1, 1);
  sys.sample_time = sample_time;
  return sys;
}

// A fixed 3-state, 2-input, 2-output system with invertible D.
StateSpace Mimo() {
  StateSpace sys;
  sys.A.resize(3, 3);
  sys.A << -1.0, 0.5, 0.0, -0.3, -2.0, 1.0, 0.2, 0.0, -4.0;
  sys.B.resize(3, 2);
  sys.B << 1.0, 0.0, 0.5, 1.0, 0.0, 2.0;
  sys.C.resize(2, 3);
  sys.C << 1.0, 0.0, 1.0, 0.0, 1.0, -1.0;
  sys.D.resize(2, 2);
  sys.D << 1.0, 0.2, -0.1, 0.8;
  return sys;
}

// The exact inverse of a system with invertible D.
StateSpace Inverse(const StateSpace& g) {
  const Eigen::MatrixXd Di = g.D.inverse();
  StateSpace inv;
  inv.A = g.A - g.B * Di * g.C;
  inv.B = g.B * Di;
  inv.C = -Di * g.C;
  inv.D = Di;
  inv.sample_time = g.sample_time;
  return inv;
}

// Controllable canonical realization of num(s)/den(s) built directly.
StateSpace FromPolynomials(const Eigen::VectorXd& num, const Eigen::VectorXd& den) {
  TransferFunction tf;
  tf.numerator = num;
  tf.denominator = den;
  return ToStateSpace(tf);
}

template <typename F>
std::string MessageOf(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<no std::invalid_argument thrown>";
}

// ---------------------------------------------------------------------------
// Discretization

TEST(LtiDiscretize, ZeroOrderHoldOfFirstOrderLagIsExponential) {
  const double K = 2.5, tau = 0.3, Ts = 0.01;
  const StateSpace d = Discretize(FirstOrderLag(K, tau), Ts);
  const double a = std::exp(-Ts / tau);
  EXPECT_NEAR(d.A(0, 0), a, 1e-15);
  EXPECT_NEAR(d.B(0, 0), K * (1.0 - a), 1e-15);
  EXPECT_EQ(d.C(0, 0), 1.0);
  EXPECT_EQ(d.D(0, 0), 0.0);
  EXPECT_EQ(d.sample_time, Ts);
  EXPECT_TRUE(d.IsDiscrete());
}

TEST(LtiDiscretize, ZeroOrderHoldOfDoubleIntegrator) {
  // x'' = u: Ad = [[1, T], [0, 1]], Bd = [T^2/2; T].
  StateSpace sys;
  sys.A = Eigen::MatrixXd::Zero(2, 2);
  sys.A(0, 1) = 1.0;
  sys.B = Eigen::MatrixXd::Zero(2, 1);
  sys.B(1, 0) = 1.0;
  sys.C = Eigen::MatrixXd::Zero(1, 2);
  sys.C(0, 0) = 1.0;
  sys.D = Eigen::MatrixXd::Zero(1, 1);
  const double T = 0.125;
  const StateSpace d = Discretize(sys, T);
  Eigen::MatrixXd Ad(2, 2), Bd(2, 1);
  Ad << 1.0, T, 0.0, 1.0;
  Bd << T * T / 2.0, T;
  EXPECT_TRUE(CompareMatrices(d.A, Ad, 1e-15));
  EXPECT_TRUE(CompareMatrices(d.B, Bd, 1e-15));
  EXPECT_EQ(RelativeDegree(d), 1);
}

TEST(LtiDiscretize, TustinOfFirstOrderLagHasClosedFormTransferFunction) {
  // s = (2/T)(z-1)/(z+1): K/(tau s + 1) = K T (z + 1) / ((2 tau + T) z - (2 tau - T)).
  const double K = 1.5, tau = 0.2, T = 0.05;
  const TransferFunction tf = ToTransferFunction(
      Discretize(FirstOrderLag(K, tau), T, {.method = DiscretizationMethod::kTustin}));
  const double g = K * T / (2.0 * tau + T), a = (2.0 * tau - T) / (2.0 * tau + T);
  ASSERT_EQ(tf.numerator.size(), 2);
  ASSERT_EQ(tf.denominator.size(), 2);
  EXPECT_NEAR(tf.numerator(0), g, 1e-15);
  EXPECT_NEAR(tf.numerator(1), g, 1e-15);
  EXPECT_NEAR(tf.denominator(0), 1.0, 1e-15);
  EXPECT_NEAR(tf.denominator(1), -a, 1e-15);
  EXPECT_EQ(tf.sample_time, T);
}

TEST(LtiDiscretize, PrewarpedTustinMatchesContinuousResponseAtPrewarpFrequency) {
  const StateSpace c = Mimo();
  const double T = 0.02, fp = 7.0;
  const Eigen::VectorXd f = Eigen::VectorXd::Constant(1, fp);
  const Eigen::MatrixXcd Gc = FrequencyResponse(c, f)[0];
  const Eigen::MatrixXcd Gw = FrequencyResponse(
      Discretize(c, T, {.method = DiscretizationMethod::kTustin, .prewarp_frequency_hz = fp}),
      f)[0];
  const Eigen::MatrixXcd Gt =
      FrequencyResponse(Discretize(c, T, {.method = DiscretizationMethod::kTustin}), f)[0];
  EXPECT_LT((Gw - Gc).cwiseAbs().maxCoeff(), 1e-13);
  // Without prewarping the frequency is warped and the responses differ.
  EXPECT_GT((Gt - Gc).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(LtiDiscretize, ZeroOrderHoldKeepsDcGainAndMapsPoles) {
  const StateSpace c = Mimo();
  const double T = 0.1;
  const StateSpace d = Discretize(c, T);
  EXPECT_TRUE(CompareMatrices(DcGain(d), DcGain(c), 1e-13));
  // Poles map as z = exp(s T); compare the characteristic polynomials.
  const Eigen::VectorXcd pc = Poles(c);
  const Eigen::VectorXcd expected = (pc * T).array().exp().matrix();
  EXPECT_TRUE(CompareMatrices(PolynomialFromRoots(Poles(d)), PolynomialFromRoots(expected), 1e-13));
}

TEST(LtiDiscretize, RejectsBadUse) {
  const StateSpace c = FirstOrderLag(1.0, 1.0);
  EXPECT_THAT(MessageOf([&] { Discretize(Discretize(c, 0.1), 0.1); }),
              HasSubstr("already discrete (sample_time = 0.1 s)"));
  EXPECT_THAT(MessageOf([&] { Discretize(c, 0.0); }),
              HasSubstr("sample_time = 0, expected a finite value > 0"));
  EXPECT_THAT(
      MessageOf([&] {
        Discretize(c, 0.01,
                   {.method = DiscretizationMethod::kTustin, .prewarp_frequency_hz = 60.0});
      }),
      HasSubstr("prewarp_frequency_hz = 60 Hz, expected below the Nyquist frequency 50 Hz"));
  EXPECT_THAT(MessageOf([&] { Discretize(c, 0.01, {.prewarp_frequency_hz = 1.0}); }),
              HasSubstr("only meaningful with method kTustin"));
  // A pole at s = 2/T cannot be mapped by Tustin.
  StateSpace unstable = FirstOrderLag(1.0, -0.05);  // pole at +20 = 2 / 0.1
  EXPECT_THAT(
      MessageOf([&] { Discretize(unstable, 0.1, {.method = DiscretizationMethod::kTustin}); }),
      HasSubstr("I - A Ts/2 is singular"));
  EXPECT_THAT(MessageOf([&] { ContinuousFromDiscrete(c); }), HasSubstr("the system is continuous"));
  StateSpace flip = Discretize(c, 0.1);
  flip.A(0, 0) = -0.5;
  EXPECT_THAT(MessageOf([&] { ContinuousFromDiscrete(flip); }),
              HasSubstr("eigenvalue -0.5 on the closed negative real axis"));
}

// ---------------------------------------------------------------------------
// Interconnection

TEST(LtiInterconnect, SeriesWithInverseIsIdentity) {
  const StateSpace g = Mimo();
  const StateSpace gi = Inverse(g);
  const Eigen::VectorXd f = (Eigen::VectorXd(5) << 0.0, 0.05, 0.5, 3.0, 20.0).finished();
  for (const StateSpace& sys : {Series(g, gi), Series(gi, g)}) {
    EXPECT_EQ(sys.states(), 6);
    for (const Eigen::MatrixXcd& G : FrequencyResponse(sys, f)) {
      EXPECT_LT((G - Eigen::MatrixXcd::Identity(2, 2)).cwiseAbs().maxCoeff(), 1e-13);
    }
  }
  // In discrete time the series connection reproduces the input sample by sample.
  const StateSpace gd = Discretize(g, 0.05);
  const Eigen::MatrixXd u = Eigen::MatrixXd::Random(40, 2);
  EXPECT_TRUE(CompareMatrices(Simulate(Series(gd, Inverse(gd)), u), u, 1e-13));
}

TEST(LtiInterconnect, SeriesIsProductOfResponses) {
  const StateSpace g1 = Mimo();
  StateSpace g2 = FromPolynomials(Eigen::Vector2d(1.0, 3.0), Eigen::Vector3d(1.0, 2.0, 5.0));
  g2 = Append(g2, FirstOrderLag(2.0, 0.5));  // 2x2
  g2.D(0, 0) = 0.5;
  const Eigen::VectorXd f = Eigen::Vector3d(0.0, 0.4, 2.0);
  const auto G1 = FrequencyResponse(g1, f), G2 = FrequencyResponse(g2, f);
  const auto S = FrequencyResponse(Series(g1, g2), f);
  const auto P = FrequencyResponse(Parallel(g1, g2), f);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT((S[k] - G2[k] * G1[k]).cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LT((P[k] - G1[k] - G2[k]).cwiseAbs().maxCoeff(), 1e-13);
  }
}

TEST(LtiInterconnect, FeedbackOfIntegratorIsFirstOrderLag) {
  const double k = 4.0;
  const StateSpace neg = Feedback(Integrator(k));
  EXPECT_NEAR(neg.A(0, 0), -k, 1e-15);
  EXPECT_NEAR(DcGain(neg)(0, 0), 1.0, 1e-15);
  EXPECT_NEAR(Poles(Feedback(Integrator(k), FeedbackSign::kPositive))(0).real(), k, 1e-15);
  // Discrete: the integrator k T / (z - 1) in negative feedback has its
  // pole at 1 - k T.
  const double T = 0.01;
  const StateSpace d = Feedback(Integrator(k * T, T));
  EXPECT_NEAR(Poles(d)(0).real(), 1.0 - k * T, 1e-15);
  EXPECT_TRUE(IsStable(d));
}

TEST(LtiInterconnect, FeedbackWithFeedthroughMatchesLoopFormula) {
  // Closed loop (I + G H)^-1 G for negative and (I - G H)^-1 G for positive feedback.
  const StateSpace g = Mimo();
  StateSpace h = Append(FirstOrderLag(0.7, 0.1), FirstOrderLag(-0.4, 0.02));
  h.D << 0.3, 0.1, 0.0, -0.2;
  const Eigen::VectorXd f = Eigen::Vector3d(0.0, 1.0, 8.0);
  const auto G = FrequencyResponse(g, f), H = FrequencyResponse(h, f);
  const auto N = FrequencyResponse(Feedback(g, h), f);
  const auto P = FrequencyResponse(Feedback(g, h, FeedbackSign::kPositive), f);
  const Eigen::MatrixXcd I = Eigen::MatrixXcd::Identity(2, 2);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT((N[k] - (I + G[k] * H[k]).partialPivLu().solve(G[k])).cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LT((P[k] - (I - G[k] * H[k]).partialPivLu().solve(G[k])).cwiseAbs().maxCoeff(), 1e-13);
  }
  // Static gains: 2 / (1 + 2 * 3).
  EXPECT_NEAR(Feedback(StaticGain(Eigen::MatrixXd::Constant(1, 1, 2.0)),
                       StaticGain(Eigen::MatrixXd::Constant(1, 1, 3.0)))
                  .D(0, 0),
              2.0 / 7.0, 1e-16);
}

TEST(LtiInterconnect, AppendIsBlockDiagonal) {
  const StateSpace a = Append(Mimo(), FirstOrderLag(3.0, 0.5));
  ASSERT_EQ(a.inputs(), 3);
  ASSERT_EQ(a.outputs(), 3);
  const Eigen::VectorXd f = Eigen::VectorXd::Constant(1, 0.7);
  const Eigen::MatrixXcd G = FrequencyResponse(a, f)[0];
  EXPECT_LT((G.topLeftCorner(2, 2) - FrequencyResponse(Mimo(), f)[0]).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT(std::abs(G(2, 2) - 3.0 / (0.5 * std::complex<double>(0.0, 2.0 * kPi * 0.7) + 1.0)),
            1e-15);
  EXPECT_EQ(G.topRightCorner(2, 1).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(G.bottomLeftCorner(1, 2).cwiseAbs().maxCoeff(), 0.0);
}

TEST(LtiInterconnect, RejectsAlgebraicLoopsMismatchesAndSampleTimes) {
  const StateSpace one = StaticGain(Eigen::MatrixXd::Ones(1, 1));
  const StateSpace minus_one = StaticGain(-Eigen::MatrixXd::Ones(1, 1));
  EXPECT_THAT(MessageOf([&] { Feedback(one, minus_one); }),
              HasSubstr("Feedback: algebraic loop, I + D_h D_g is singular"));
  EXPECT_THAT(MessageOf([&] { Feedback(one, FeedbackSign::kPositive); }),
              HasSubstr("algebraic loop, I - D_h D_g is singular"));
  // 3 * (1/3) rounds to 1 - eps, still an algebraic loop.
  EXPECT_THAT(MessageOf([&] {
                Feedback(StaticGain(Eigen::MatrixXd::Constant(1, 1, 3.0)),
                         StaticGain(Eigen::MatrixXd::Constant(1, 1, -1.0 / 3.0)));
              }),
              HasSubstr("algebraic loop"));
  EXPECT_THAT(MessageOf([&] { Series(Mimo(), FirstOrderLag(1.0, 1.0)); }),
              HasSubstr("Series: g1 has 2 outputs but g2 has 1 inputs"));
  EXPECT_THAT(MessageOf([&] { Parallel(Mimo(), FirstOrderLag(1.0, 1.0)); }),
              HasSubstr("Parallel: g1 is 2x2 but g2 is 1x1"));
  EXPECT_THAT(MessageOf([&] { Feedback(Mimo(), FirstOrderLag(1.0, 1.0)); }),
              HasSubstr("expected h to be 2x2"));
  EXPECT_THAT(MessageOf([&] { Feedback(StaticGain(Eigen::MatrixXd::Ones(2, 1))); }),
              HasSubstr("unity feedback needs a square g, got 2 outputs and 1 inputs"));
  EXPECT_THAT(MessageOf([&] { Series(Integrator(1.0, 0.01), Integrator(1.0, 0.02)); }),
              HasSubstr("Series: sample times differ (0.01 s and 0.02 s"));
  EXPECT_THAT(MessageOf([&] { Append(Integrator(1.0), Integrator(1.0, 0.02)); }),
              HasSubstr("Append: sample times differ (0 s and 0.02 s"));
}

// ---------------------------------------------------------------------------
// Validation

TEST(LtiValidate, NamesTheMatrixAndSizes) {
  StateSpace s = Mimo();
  s.B = Eigen::MatrixXd::Zero(2, 2);
  EXPECT_THAT(MessageOf([&] { ValidateStateSpace(s, "plant"); }),
              HasSubstr("plant: B is 2x2 but A is 3x3, expected B with 3 rows"));
  s = Mimo();
  s.C = Eigen::MatrixXd::Zero(2, 4);
  EXPECT_THAT(MessageOf([&] { Poles(s); }),
              HasSubstr("Poles: C is 2x4 but A is 3x3, expected C with 3 columns"));
  s = Mimo();
  s.D = Eigen::MatrixXd::Zero(1, 2);
  EXPECT_THAT(MessageOf([&] { ValidateStateSpace(s); }),
              HasSubstr("system: D is 1x2, expected 2x2 (rows of C x columns of B)"));
  s = Mimo();
  s.A = Eigen::MatrixXd::Zero(3, 2);
  EXPECT_THAT(MessageOf([&] { ValidateStateSpace(s); }), HasSubstr("A is 3x2, expected a square"));
  s = Mimo();
  s.C(1, 2) = std::nan("");
  EXPECT_THAT(MessageOf([&] { ValidateStateSpace(s); }), HasSubstr("C(1,2) = nan is not finite"));
  s = Mimo();
  s.sample_time = -1.0;
  std::string why;
  EXPECT_FALSE(IsValid(s, &why));
  EXPECT_THAT(why, HasSubstr("sample_time = -1, expected 0 (continuous) or a finite positive"));
  EXPECT_TRUE(IsValid(Mimo(), &why));
}

// ---------------------------------------------------------------------------
// Transfer functions

TEST(LtiTransferFunction, RoundTripKeepsResponse) {
  TransferFunction tf;
  tf.numerator = Eigen::Vector3d(0.5, -1.0, 2.0);
  tf.denominator = (Eigen::VectorXd(4) << 2.0, 3.0, 4.0, 1.0).finished();
  const StateSpace ss = ToStateSpace(tf);
  EXPECT_EQ(ss.states(), 3);
  const TransferFunction back = ToTransferFunction(ss);
  // Monic denominator: everything divided by the leading 2.
  EXPECT_TRUE(CompareMatrices(back.denominator, tf.denominator / 2.0, 1e-14));
  EXPECT_TRUE(CompareMatrices(back.numerator,
                              (Eigen::VectorXd(4) << 0.0, 0.25, -0.5, 1.0).finished(), 1e-14));
  const Eigen::VectorXd f = Eigen::Vector3d(0.0, 0.3, 5.0);
  const Eigen::VectorXcd g = FrequencyResponse(tf, f);
  const auto G = FrequencyResponse(ss, f);
  for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(g(k) - G[k](0, 0)), 1e-14);
  EXPECT_TRUE(IsStrictlyProper(tf));
}

TEST(LtiTransferFunction, ProperAndStaticCases) {
  TransferFunction tf;
  tf.numerator = Eigen::Vector2d(3.0, 1.0);
  tf.denominator = Eigen::Vector2d(1.0, 2.0);  // 3 - 5/(s+2)
  const StateSpace ss = ToStateSpace(tf);
  EXPECT_EQ(ss.D(0, 0), 3.0);
  EXPECT_EQ(ss.C(0, 0), -5.0);
  EXPECT_EQ(RelativeDegree(ss), 0);
  EXPECT_TRUE(IsProper(tf));
  EXPECT_FALSE(IsStrictlyProper(tf));
  tf.numerator = Eigen::VectorXd::Constant(1, 2.0);
  tf.denominator = Eigen::Vector2d(0.0, 4.0);  // leading zero: a static gain 0.5
  const StateSpace gain = ToStateSpace(tf);
  EXPECT_EQ(gain.states(), 0);
  EXPECT_EQ(gain.D(0, 0), 0.5);
}

TEST(LtiTransferFunction, RejectsImproperAndInvalid) {
  TransferFunction tf;
  tf.numerator = Eigen::Vector3d(1.0, 0.0, 1.0);
  tf.denominator = Eigen::Vector2d(1.0, 1.0);
  EXPECT_THAT(MessageOf([&] { ToStateSpace(tf); }),
              HasSubstr("improper transfer function (numerator degree 2 > denominator degree 1)"));
  tf.denominator = Eigen::Vector2d(0.0, 0.0);
  EXPECT_THAT(MessageOf([&] { ToStateSpace(tf); }), HasSubstr("denominator is identically zero"));
  tf.denominator = Eigen::VectorXd();
  EXPECT_THAT(MessageOf([&] { ToStateSpace(tf); }), HasSubstr("denominator is empty"));
  EXPECT_THAT(MessageOf([&] { ToTransferFunction(Mimo(), 2, 0); }),
              HasSubstr("channel (output 0, input 2) does not exist; the system has 2 outputs"));
}

TEST(LtiTransferFunction, PolynomialRootsAndExpansion) {
  // (x - 1)(x + 2)(x^2 + 2x + 5) = x^4 + 3x^3 + 5x^2 + x - 10 ... verify both ways.
  Eigen::VectorXcd r(4);
  r << 1.0, -2.0, std::complex<double>(-1.0, 2.0), std::complex<double>(-1.0, -2.0);
  const Eigen::VectorXd p = PolynomialFromRoots(r);
  EXPECT_TRUE(
      CompareMatrices(p, (Eigen::VectorXd(5) << 1.0, 3.0, 5.0, 1.0, -10.0).finished(), 1e-14));
  const Eigen::VectorXcd roots = PolynomialRoots(p);
  ASSERT_EQ(roots.size(), 4);
  for (Eigen::Index i = 0; i < 4; ++i) EXPECT_LT((roots.array() - r(i)).abs().minCoeff(), 1e-12);
  EXPECT_EQ(PolynomialRoots(Eigen::Vector3d(0.0, 0.0, 3.0)).size(), 0);
  EXPECT_EQ(PolynomialDegree(Eigen::Vector3d(0.0, 2.0, 3.0)), 1);
  EXPECT_EQ(PolynomialDegree(Eigen::Vector2d(0.0, 0.0)), -1);
}

// ---------------------------------------------------------------------------
// Poles, zeros, relative degree

// sigma_min / sigma_max of the Rosenbrock matrix [[A - zI, B], [C, D]]:
// zero at an invariant zero of a square system.
double RosenbrockRankGap(const StateSpace& s, std::complex<double> z) {
  const Eigen::Index n = s.states(), m = s.inputs(), p = s.outputs();
  Eigen::MatrixXcd P(n + p, n + m);
  P << s.A.cast<std::complex<double>>() - z * Eigen::MatrixXcd::Identity(n, n),
      s.B.cast<std::complex<double>>(), s.C.cast<std::complex<double>>(),
      s.D.cast<std::complex<double>>();
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXcd>(P).singularValues();
  return sv(sv.size() - 1) / sv(0);
}

TEST(LtiZeros, SisoWithHighRelativeDegree) {
  // (s + 1)(s - 2) / (s^5 + ...): two finite zeros, three at infinity.
  const StateSpace s =
      FromPolynomials(Eigen::Vector3d(1.0, -1.0, -2.0),
                      (Eigen::VectorXd(6) << 1.0, 6.0, 15.0, 20.0, 15.0, 6.0).finished());
  Eigen::VectorXcd z = Zeros(s);
  ASSERT_EQ(z.size(), 2);
  if (z(0).real() > z(1).real()) std::swap(z(0), z(1));
  EXPECT_LT(std::abs(z(0) - std::complex<double>(-1.0, 0.0)), 1e-12);
  EXPECT_LT(std::abs(z(1) - std::complex<double>(2.0, 0.0)), 1e-12);
  EXPECT_EQ(RelativeDegree(s), 3);
  // Discrete pure delay z^-4 realized as a shift register: no finite zeros.
  StateSpace delay;
  delay.A = Eigen::MatrixXd::Zero(4, 4);
  delay.A.bottomLeftCorner(3, 3).setIdentity();
  delay.B = Eigen::MatrixXd::Zero(4, 1);
  delay.B(0, 0) = 1.0;
  delay.C = Eigen::MatrixXd::Zero(1, 4);
  delay.C(0, 3) = 1.0;
  delay.D = Eigen::MatrixXd::Zero(1, 1);
  delay.sample_time = 0.001;
  EXPECT_EQ(Zeros(delay).size(), 0);
  EXPECT_EQ(RelativeDegree(delay), 4);
}

// Found by the learning-design fuzzer (fuzz/corpus/design_config/
// joint_stiff_zeros.yaml: a joint so stiff that B is numerically zero next
// to A). B = C = D = 0: the reductions leave no outputs, G(s) = 0 has no
// finite zeros, and no SVD of the empty [C D] is taken (it read past it).
TEST(LtiZeros, NoCouplingLeavesNoOutputsAndNoFiniteZeros) {
  StateSpace s;
  s.A = (Eigen::MatrixXd(2, 2) << 2.0, 0.0, 1.0, 0.5).finished();
  s.B = Eigen::MatrixXd::Zero(2, 1);
  s.C = Eigen::MatrixXd::Zero(1, 2);
  s.D = Eigen::MatrixXd::Zero(1, 1);
  EXPECT_EQ(Zeros(s).size(), 0);
  s.sample_time = 0.002;
  EXPECT_EQ(Zeros(s).size(), 0);
}

TEST(LtiZeros, SquareMimoWithoutFeedthroughSatisfiesRosenbrockRankDrop) {
  // D = 0 and C B invertible: exactly n - m finite zeros.
  StateSpace s = Mimo();
  s.D.setZero();
  s.B << 1.0, 0.0, 0.5, 1.0, 0.0, 2.0;
  const Eigen::VectorXcd z = Zeros(s);
  ASSERT_EQ(z.size(), 1);
  EXPECT_LT(RosenbrockRankGap(s, z(0)), 1e-14);
  EXPECT_GT(RosenbrockRankGap(s, z(0) + 0.1), 1e-3);  // and nowhere near
  EXPECT_EQ(RelativeDegree(s), 1);
  // With the invertible D the zeros are eig(A - B D^-1 C), n of them.
  const Eigen::VectorXcd zd = Zeros(Mimo());
  ASSERT_EQ(zd.size(), 3);
  for (Eigen::Index i = 0; i < 3; ++i) EXPECT_LT(RosenbrockRankGap(Mimo(), zd(i)), 1e-14);
}

TEST(LtiZeros, NonSquareSystemsKeepOnlyCommonZeros) {
  // Two outputs (s+2)(s+4) and (s+2)(s+6) over (s+1)(s+3)(s+5): the only
  // invariant zero of the 2x1 system is -2, and of its 1x2 dual as well.
  const StateSpace a = FromPolynomials(Eigen::Vector3d(1.0, 6.0, 8.0),
                                       (Eigen::VectorXd(4) << 1.0, 9.0, 23.0, 15.0).finished());
  StateSpace tall = a;
  tall.C.resize(2, 3);
  tall.C.row(0) = a.C.row(0);
  tall.C.row(1) = FromPolynomials(Eigen::Vector3d(1.0, 8.0, 12.0),
                                  (Eigen::VectorXd(4) << 1.0, 9.0, 23.0, 15.0).finished())
                      .C.row(0);
  tall.D = Eigen::MatrixXd::Zero(2, 1);
  const Eigen::VectorXcd z = Zeros(tall);
  ASSERT_EQ(z.size(), 1);
  EXPECT_LT(std::abs(z(0) - std::complex<double>(-2.0, 0.0)), 1e-12);
  StateSpace wide;
  wide.A = tall.A.transpose();
  wide.B = tall.C.transpose();
  wide.C = tall.B.transpose();
  wide.D = tall.D.transpose();
  const Eigen::VectorXcd zw = Zeros(wide);
  ASSERT_EQ(zw.size(), 1);
  EXPECT_LT(std::abs(zw(0) - std::complex<double>(-2.0, 0.0)), 1e-12);
  // A generic tall system has no zeros.
  StateSpace generic = Mimo();
  generic.B = generic.B.leftCols(1).eval();
  generic.D = generic.D.leftCols(1).eval();
  EXPECT_EQ(Zeros(generic).size(), 0);
}

TEST(LtiZeros, ComplexZerosComeInExactConjugatePairs) {
  // (s^2 + 2 s + 10) / (s^3 + 3 s^2 + 3 s + 1): zeros -1 +- 3j.
  const StateSpace s = FromPolynomials(Eigen::Vector3d(1.0, 2.0, 10.0),
                                       (Eigen::VectorXd(4) << 1.0, 3.0, 3.0, 1.0).finished());
  const Eigen::VectorXcd z = Zeros(s);
  ASSERT_EQ(z.size(), 2);
  EXPECT_EQ(z(0), std::conj(z(1)));
  EXPECT_LT(std::abs(z(0).real() + 1.0), 1e-12);
  EXPECT_LT(std::abs(std::abs(z(0).imag()) - 3.0), 1e-12);
}

TEST(LtiRelativeDegree, RejectsZeroSystem) {
  StateSpace s = Mimo();
  s.C.setZero();
  s.D.setZero();
  EXPECT_THAT(MessageOf([&] { RelativeDegree(s); }),
              HasSubstr("h_0..h_3 are all zero, so the transfer function is zero"));
  EXPECT_THAT(MessageOf([&] { RelativeDegree(Mimo(), 1.5); }),
              HasSubstr("tolerance = 1.5, expected 0 <= tolerance < 1"));
  EXPECT_THAT(MessageOf([&] { MarkovParameters(Mimo(), -1); }),
              HasSubstr("K = -1, expected K >= 0"));
}

// ---------------------------------------------------------------------------
// Frequency response, stability, DC gain

TEST(LtiResponse, FirstOrderLagClosedForm) {
  const double K = 2.0, tau = 0.05;
  const Eigen::VectorXd f = Eigen::Vector3d(0.0, 1.0 / (2.0 * kPi * tau), 100.0);
  const auto G = FrequencyResponse(FirstOrderLag(K, tau), f);
  EXPECT_LT(std::abs(G[0](0, 0) - K), 1e-15);
  // At the corner frequency: K / (1 + j), magnitude K / sqrt 2, phase -45 degrees.
  EXPECT_LT(std::abs(G[1](0, 0) - K / std::complex<double>(1.0, 1.0)), 1e-15);
  // Discrete: ZOH lag b / (z - a) at z = exp(j w T).
  const double T = 0.01;
  const StateSpace d = Discretize(FirstOrderLag(K, tau), T);
  const double a = std::exp(-T / tau);
  const std::complex<double> z = std::polar(1.0, 2.0 * kPi * 3.0 * T);
  EXPECT_LT(std::abs(FrequencyResponse(d, Eigen::VectorXd::Constant(1, 3.0))[0](0, 0) -
                     K * (1.0 - a) / (z - a)),
            1e-14);
}

TEST(LtiResponse, DcGainStabilityAndPoles) {
  EXPECT_NEAR(DcGain(FirstOrderLag(3.0, 0.2))(0, 0), 3.0, 1e-15);
  EXPECT_TRUE(IsStable(FirstOrderLag(3.0, 0.2)));
  EXPECT_FALSE(IsStable(FirstOrderLag(3.0, 0.2), 6.0));  // pole -5 is not left of -6
  EXPECT_FALSE(IsStable(Integrator(1.0)));
  EXPECT_FALSE(IsStable(Integrator(1.0, 0.1)));
  EXPECT_TRUE(IsStable(Discretize(Mimo(), 0.1)));
  EXPECT_FALSE(IsStable(FirstOrderLag(1.0, -1.0)));
  const Eigen::MatrixXd dc = DcGain(Mimo());
  EXPECT_TRUE(CompareMatrices(dc, Mimo().D - Mimo().C * Mimo().A.inverse() * Mimo().B, 1e-14));
  EXPECT_THAT(MessageOf([&] { DcGain(Integrator(1.0)); }),
              HasSubstr("DcGain: the system has a pole at s = 0 (e.g. an integrator)"));
  EXPECT_THAT(MessageOf([&] { DcGain(Integrator(1.0, 0.1)); }), HasSubstr("pole at z = 1"));
  EXPECT_THAT(MessageOf([&] { FrequencyResponse(Integrator(1.0), Eigen::VectorXd::Zero(1)); }),
              HasSubstr("frequency 0 Hz (s = 0 + 0j) is a pole of the system"));
}

TEST(LtiSimulate, ImpulseResponseEqualsMarkovParameters) {
  const StateSpace d = Discretize(Mimo(), 0.05);
  const int K = 10;
  const std::vector<Eigen::MatrixXd> h = MarkovParameters(d, K);
  for (Eigen::Index j = 0; j < 2; ++j) {
    Eigen::MatrixXd u = Eigen::MatrixXd::Zero(K + 1, 2);
    u(0, j) = 1.0;
    const Eigen::MatrixXd y = Simulate(d, u);
    for (int k = 0; k <= K; ++k) {
      EXPECT_TRUE(
          CompareMatrices(y.row(k).transpose(), h[static_cast<std::size_t>(k)].col(j), 1e-15));
    }
  }
}

TEST(LtiSimulate, RejectsBadUse) {
  EXPECT_THAT(MessageOf([&] { Simulate(Mimo(), Eigen::MatrixXd::Zero(3, 2)); }),
              HasSubstr("must be discrete"));
  const StateSpace d = Discretize(Mimo(), 0.05);
  EXPECT_THAT(MessageOf([&] { Simulate(d, Eigen::MatrixXd::Zero(3, 3)); }),
              HasSubstr("Simulate: u is 3x3, expected N x 2"));
  EXPECT_THAT(
      MessageOf([&] { Simulate(d, Eigen::MatrixXd::Zero(3, 2), Eigen::VectorXd::Zero(2)); }),
      HasSubstr("x0 has 2 entries, expected 3"));
}

}  // namespace
}  // namespace ilc
