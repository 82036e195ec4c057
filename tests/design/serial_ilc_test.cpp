// The serial ILC law (eqs. 12-13) on SISO discrete plants without the
// robot: one-step convergence with an exact inverse, the lifted fixed
// point, and the frequency-domain criterion max |Q (1 - L P)| < 1
// predicting convergence and divergence.

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "eigen_compare.h"
#include "ilc/core/lti.h"
#include "ilc/core/transfer_function.h"
#include "ilc/design/serial_ilc.h"

namespace ilc::design {
namespace {

using ilc::testing::CompareMatrices;
using ilc::testing::Tolerance;

constexpr double kPi = std::numbers::pi;

// sin^2 bump of height `height` on [t0, t1] s, zero elsewhere.
Eigen::VectorXd Bump(Eigen::Index n, double ts, double t0, double t1, double height) {
  Eigen::VectorXd r = Eigen::VectorXd::Zero(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * ts;
    if (t > t0 && t < t1) r(k) = height * std::pow(std::sin(kPi * (t - t0) / (t1 - t0)), 2);
  }
  return r;
}

Eigen::VectorXd Convolve(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  Eigen::VectorXd c = Eigen::VectorXd::Zero(a.size() + b.size() - 1);
  for (Eigen::Index i = 0; i < a.size(); ++i) c.segment(i, b.size()) += a(i) * b;
  return c;
}

// The sandbox of the paper's phenomenon, continuous: a nominal 5 Hz servo
// P_nom(s) = w_b^2 / (s^2 + 2 0.7 w_b s + w_b^2) and the true plant
// P = P_nom R with a lightly damped 3.2 Hz resonance that L does not know,
// R(s) = (w_r / w_z)^2 (s^2 + 2 0.1 w_z s + w_z^2) / (s^2 + 2 0.03 w_r s + w_r^2),
// w_z = 2 pi 4.5 Hz. Both discretized by ZOH at 1 kHz. `scale` multiplies
// every frequency (with the Q cutoff and 1/trial length scaled alike, the
// iteration is the same; used to keep the lifted test small).
struct Sandbox {
  static constexpr double kTs = 1e-3;
  StateSpace nominal, plant;
  explicit Sandbox(double scale = 1.0) {
    const double wb = 2 * kPi * 5.0 * scale, wr = 2 * kPi * 3.2 * scale,
                 wz = 2 * kPi * 4.5 * scale;
    const Eigen::Vector3d servo(1.0, 2 * 0.7 * wb, wb * wb);
    const Eigen::Vector3d zeros(1.0, 2 * 0.1 * wz, wz * wz);
    const Eigen::Vector3d mode(1.0, 2 * 0.03 * wr, wr * wr);
    const Eigen::VectorXd gain = Eigen::VectorXd::Constant(1, wb * wb);
    nominal = Discretize(ToStateSpace(TransferFunction{gain, servo, 0.0}), kTs);
    const Eigen::VectorXd num = Convolve(gain * (wr * wr) / (wz * wz), zeros);
    plant = Discretize(ToStateSpace(TransferFunction{num, Convolve(servo, mode), 0.0}), kTs);
  }
  SerialIlcChannel Channel(double cutoff_hz, LearningOrder order = LearningOrder::kFilterBeforeLearning) const {
    PlantInverseOptions inverse;
    inverse.cancellable_zero_radius = 0.9;  // leave the sampling zero near -1 to ZPETC
    QFilterOptions q;
    q.cutoff_hz = cutoff_hz;
    SerialIlcOptions options;
    options.order = order;
    return SerialIlcChannel("joint", PlantInverse::FromStateSpace(nominal, inverse),
                            QFilter(q, kTs), options);
  }
};

// e_j = r - P (r + c_j) for corrections c_j = Update(c_{j-1}, e_{j-1}); returns ||e_j||_2.
std::vector<double> Iterate(const SerialIlcChannel& channel, const StateSpace& plant,
                            const Eigen::VectorXd& r, int trials, Eigen::VectorXd* last_error,
                            Eigen::VectorXd* last_correction = nullptr) {
  Eigen::VectorXd c = Eigen::VectorXd::Zero(r.size());
  std::vector<double> norms;
  Eigen::VectorXd e;
  for (int j = 0; j <= trials; ++j) {
    e = r - Simulate(plant, r + c).col(0);
    norms.push_back(e.norm());
    if (j < trials) c = channel.Update(c, e);
  }
  if (last_error != nullptr) *last_error = e;
  if (last_correction != nullptr) *last_correction = c;
  return norms;
}

TEST(SerialIlc, ExactInverseWithoutQConvergesInOneTrial) {
  // G(z) = 0.3 (z - 0.5) / ((z - 0.9)(z^2 - 1.6 z + 0.65)), minimum phase.
  Eigen::VectorXcd poles(3);
  poles << 0.9, std::complex<double>(0.8, 0.1), std::complex<double>(0.8, -0.1);
  const TransferFunction g{0.3 * Eigen::Vector2d(1.0, -0.5), PolynomialFromRoots(poles), 0.01};
  PlantInverseOptions exact;
  exact.method = InversionMethod::kExact;
  const SerialIlcChannel channel("x", PlantInverse::FromTransferFunction(g, exact), QFilter());
  const Eigen::VectorXd r = Bump(600, 0.01, 0.5, 4.5, 1.0);
  Eigen::VectorXd e1;
  const std::vector<double> norms = Iterate(channel, ToStateSpace(g), r, 1, &e1);
  ASSERT_GT(norms[0], 0.1);
  const Eigen::Index m = 600 - channel.learning_filter().preview();  // needs e beyond the end
  EXPECT_TRUE(CompareMatrices(e1.head(m), Eigen::VectorXd::Zero(m), 1e-12 * norms[0]));
}

TEST(SerialIlc, QBelowTheResonanceContractsToTheLiftedFixedPoint) {
  // Frequencies doubled (Q at 4 Hz, a 0.5 s trial): the iteration of a
  // 1 s trial of the 2 Hz design at a quarter of the lifted cost.
  const Sandbox sandbox(2.0);
  const SerialIlcChannel channel = sandbox.Channel(4.0);
  const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(5001, 0.0, 500.0);
  const ConvergenceReport report = ConvergenceFactor(channel, sandbox.plant, f);
  EXPECT_TRUE(report.Converges()) << report.max_factor << " at " << report.max_at_hz << " Hz";
  EXPECT_LT(report.max_factor, 0.5);

  // Lifted operators (every step of the law is linear, end extensions
  // included): columns are the responses to unit vectors. Fixed point of
  // c = Q c + L Q (d - P c), d = e_0 = r - P r:
  // (I - Q + L Q P) c = L Q d, e = d - P c.
  const Eigen::Index n = 500;
  const Eigen::VectorXd r = Bump(n, Sandbox::kTs, 0.05, 0.45, 1.0);
  Eigen::MatrixXd pm(n, n), qm(n, n), lm(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::VectorXd unit = Eigen::VectorXd::Unit(n, i);
    pm.col(i) = Simulate(sandbox.plant, unit).col(0);
    qm.col(i) = channel.q_filter().Apply(unit);
    lm.col(i) = channel.learning_filter().Apply(unit);
  }
  const Eigen::VectorXd d = r - pm * r;
  const Eigen::MatrixXd lq = lm * qm;
  const Eigen::VectorXd c_inf = (Eigen::MatrixXd::Identity(n, n) - qm + lq * pm)
                                    .partialPivLu()
                                    .solve(lq * d);
  const Eigen::VectorXd e_inf = d - pm * c_inf;

  // The iteration contracts towards it at every trial.
  Eigen::VectorXd c = Eigen::VectorXd::Zero(n);
  double distance = (d - e_inf).norm();
  for (int j = 1; j <= 30; ++j) {
    c = channel.Update(c, r - Simulate(sandbox.plant, r + c).col(0));
    const double next = (r - Simulate(sandbox.plant, r + c).col(0) - e_inf).norm();
    EXPECT_LT(next, 0.5 * distance) << "trial " << j;
    distance = next;
    if (distance < 1e-12 * d.norm()) break;
  }
  EXPECT_LT(distance, 1e-10 * d.norm());
  EXPECT_TRUE(CompareMatrices(c, c_inf, 1e-9 * c_inf.cwiseAbs().maxCoeff()));
  // Learning removes most of the error; what remains is above the Q band.
  EXPECT_LT(e_inf.norm(), 0.3 * d.norm());
}

TEST(SerialIlc, EndExtensionsDecideConvergenceOnAFiniteTrial) {
  // The default ends (Q: constant, L: odd reflection) converge; Q with odd
  // reflection and an L that holds the end values diverge although
  // max |Q (1 - L P)| < 1: the frequency-domain criterion assumes long
  // trials, the ends are part of the design.
  const Sandbox sandbox;
  const Eigen::VectorXd r = Bump(3000, Sandbox::kTs, 0.5, 2.5, 1.0);
  const std::vector<double> good = Iterate(sandbox.Channel(2.0), sandbox.plant, r, 25, nullptr);
  EXPECT_LT(good.back(), 0.1 * good.front());
  EXPECT_NEAR(good.back(), good[good.size() - 2], 1e-6 * good.back());
  PlantInverseOptions hold;
  hold.cancellable_zero_radius = 0.9;
  hold.extension = EndExtension::kHold;
  QFilterOptions odd;
  odd.pad_type = PadType::kOdd;
  const SerialIlcChannel bad("joint", PlantInverse::FromStateSpace(sandbox.nominal, hold),
                             QFilter(odd, Sandbox::kTs));
  EXPECT_TRUE(ConvergenceFactor(bad, sandbox.plant, Eigen::VectorXd::LinSpaced(501, 0.0, 500.0))
                  .Converges());
  const std::vector<double> diverging = Iterate(bad, sandbox.plant, r, 25, nullptr);
  EXPECT_GT(diverging.back(), 1e3 * diverging.front());
}

TEST(SerialIlc, WithMeasurementNoiseOnlyFilteringBeforeLearningConverges) {
  // Gaussian noise of 1e-3 (0.5 % of the reference's peak) on the measured
  // error. L differentiates twice; applied before Q (eq. 12 as written) the
  // amplified noise reaches the ends of the trial and the error grows,
  // applied after Q it converges to the noise-free floor.
  const Sandbox sandbox;
  const Eigen::Index n = 3000;
  const Eigen::VectorXd r = Bump(n, Sandbox::kTs, 0.5, 2.5, 1.0);
  for (const LearningOrder order :
       {LearningOrder::kFilterBeforeLearning, LearningOrder::kFilterAfterLearning}) {
    const SerialIlcChannel channel = sandbox.Channel(2.0, order);
    std::mt19937 generator(7);
    std::normal_distribution<double> noise(0.0, 1e-3);
    Eigen::VectorXd c = Eigen::VectorXd::Zero(n);
    std::vector<double> norms;  // of the noise-free error
    for (int j = 0; j <= 20; ++j) {
      const Eigen::VectorXd e = r - Simulate(sandbox.plant, r + c).col(0);
      norms.push_back(e.norm());
      Eigen::VectorXd measured = e;
      for (Eigen::Index k = 0; k < n; ++k) measured(k) += noise(generator);
      c = channel.Update(c, measured);
    }
    const double worst = *std::max_element(norms.begin() + 1, norms.end());
    if (order == LearningOrder::kFilterBeforeLearning) {
      EXPECT_LT(worst, 0.15 * norms.front());
      EXPECT_LT(norms.back(), 0.1 * norms.front());
    } else {
      EXPECT_GT(worst, norms.front());
    }
  }
}

TEST(SerialIlc, QAboveTheResonanceIsPredictedToDivergeAndDoes) {
  const Sandbox sandbox;
  const SerialIlcChannel channel = sandbox.Channel(10.0);
  const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(5001, 0.0, 500.0);
  const ConvergenceReport report = ConvergenceFactor(channel, sandbox.plant, f);
  EXPECT_FALSE(report.Converges());
  EXPECT_GT(report.max_factor, 2.0);
  EXPECT_NEAR(report.max_at_hz, 3.2, 0.3);
  // The criterion is for trials long compared with the mode's decay time
  // 1 / (0.03 w_r) = 1.7 s; on a 1 s trial the error first grows ~1.4x and
  // then converges, on 6 s it diverges.
  const Eigen::VectorXd r = Bump(6000, Sandbox::kTs, 0.1, 0.9, 1.0);
  const std::vector<double> norms = Iterate(channel, sandbox.plant, r, 30, nullptr);
  EXPECT_GT(norms.back(), 1e6 * norms.front());
}

TEST(SerialIlc, FilteringBeforeOrAfterLearningAgreeAwayFromTheEnds) {
  const Sandbox sandbox;
  const Eigen::Index n = 3000;
  Eigen::VectorXd e = Bump(n, Sandbox::kTs, 1.0, 2.0, 1e-3);
  for (Eigen::Index k = 0; k < n; ++k) e(k) *= 1.0 + 0.3 * std::sin(2 * kPi * 3.0 * k * Sandbox::kTs);
  const Eigen::VectorXd c = 0.1 * Bump(n, Sandbox::kTs, 0.8, 2.2, 1.0);
  const Eigen::VectorXd before = sandbox.Channel(2.0).Update(c, e);
  const Eigen::VectorXd after = sandbox.Channel(2.0, LearningOrder::kFilterAfterLearning).Update(c, e);
  // Both are Q c + Q L e on the interior, where every transient has decayed.
  EXPECT_TRUE(CompareMatrices(before.segment(500, 2000), after.segment(500, 2000),
                              1e-6 * before.cwiseAbs().maxCoeff()));
}

TEST(SerialIlc, TaperFadesTheCorrectionInAndOut) {
  const Sandbox sandbox;
  SerialIlcChannel plain = sandbox.Channel(2.0);
  SerialIlcOptions options;
  options.taper_start_s = 0.2;
  options.taper_end_s = 0.1;
  const SerialIlcChannel tapered("joint", plain.learning_filter(), plain.q_filter(), options);
  const Eigen::Index n = 1000;
  const Eigen::VectorXd e = Eigen::VectorXd::Constant(n, 1e-3) + Bump(n, 1e-3, 0.0, 1.0, 1e-3);
  const Eigen::VectorXd a = plain.Update(Eigen::VectorXd::Zero(n), e);
  const Eigen::VectorXd b = tapered.Update(Eigen::VectorXd::Zero(n), e);
  EXPECT_EQ(b(0), 0.0);
  EXPECT_NEAR(b(100), 0.5 * a(100), 1e-15);  // half way through the 200-sample fade-in
  EXPECT_NEAR(b(n - 1 - 50), 0.5 * a(n - 1 - 50), 1e-15);
  EXPECT_EQ(b.segment(200, 700), a.segment(200, 700));
  EXPECT_LT(std::abs(b(n - 1)), 1e-3 * std::abs(a(n - 1)) + 1e-300);
}

TEST(SerialIlc, QFilterResponses) {
  QFilterOptions butter;  // 5th order, 2 Hz, zero phase
  const QFilter q(butter, 1e-3);
  Eigen::VectorXd f(3);
  f << 0.0, 2.0, 20.0;
  const Eigen::VectorXcd h = q.FrequencyResponse(f);
  EXPECT_NEAR(h(0).real(), 1.0, 1e-10);
  EXPECT_NEAR(h(1).real(), 0.5, 1e-9);  // |H(fc)|^2 = 1/2
  EXPECT_LT(h(2).real(), 1e-9);         // (2/20)^10 = 1e-10
  EXPECT_EQ(h.imag(), Eigen::VectorXd::Zero(3));
  // A constant passes unchanged; a 20 Hz sine is removed.
  EXPECT_TRUE(CompareMatrices(q.Apply(Eigen::VectorXd::Constant(3000, 2.5)),
                              Eigen::VectorXd::Constant(3000, 2.5), 1e-10));

  // Q(s) = 1 / (tau s + 1) by ZOH, causal: H(z) = (1 - a) z^-1 / (1 - a z^-1), a = exp(-Ts/tau).
  QFilterOptions first;
  first.kind = QFilterKind::kContinuous;
  const double tau = 1.0 / (2 * kPi * 2.0);
  first.numerator = Eigen::VectorXd::Ones(1);
  first.denominator = Eigen::Vector2d(tau, 1.0);
  first.zero_phase = false;
  const QFilter causal(first, 1e-3);
  const double a = std::exp(-1e-3 / tau);
  const Eigen::VectorXcd hc = causal.FrequencyResponse(f);
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    const std::complex<double> zinv = std::polar(1.0, -2 * kPi * f(i) * 1e-3);
    const std::complex<double> expected = (1.0 - a) * zinv / (1.0 - a * zinv);
    EXPECT_LT(std::abs(hc(i) - expected), 1e-12) << "f = " << f(i);
  }
  Eigen::VectorXd step = Eigen::VectorXd::Ones(5);
  step(0) = 0.0;
  const Eigen::VectorXd y = causal.Apply(step);
  EXPECT_NEAR(y(1), 0.0, 1e-15);  // one sample of delay
  EXPECT_NEAR(y(2), 1.0 - a, 1e-15);
  EXPECT_NEAR(y(3), (1.0 - a) * (1.0 + a), 1e-15);
}

TEST(SerialIlc, RefusesBadOptionsAndSizes) {
  QFilterOptions q;
  q.cutoff_hz = 600.0;
  try {
    QFilter(q, 1e-3);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("below the Nyquist frequency 500 Hz"), std::string::npos)
        << e.what();
  }
  QFilterOptions improper;
  improper.kind = QFilterKind::kContinuous;
  improper.numerator = Eigen::Vector2d(1.0, 0.0);
  improper.denominator = Eigen::VectorXd::Ones(1);
  std::string why;
  EXPECT_FALSE(improper.IsValid(&why));
  EXPECT_EQ(why, "numerator degree 1 > denominator degree 0: Q(s) must be proper");
  SerialIlcOptions options;
  options.learning_gain = 0.0;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_EQ(why, "learning_gain = 0 must be finite and > 0");

  const Sandbox sandbox;
  const SerialIlc law({sandbox.Channel(2.0)});
  try {
    law.Update(Eigen::MatrixXd::Zero(100, 1), Eigen::MatrixXd::Zero(99, 1));
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("100x1 and errors 99x1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SerialIlc({sandbox.Channel(2.0), sandbox.Channel(3.0)}), std::invalid_argument);
}

}  // namespace
}  // namespace ilc::design
