// Frequency-domain convergence: max_f |Q| |1 - L P| < 1 predicts whether
// the sandbox's trial sequence converges or diverges, on a plant with two
// samples of delay that the design model does not know; the same check over
// a set of models sampled from a parameter covariance; the sampling itself
// against the covariance it was given.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>

#include "ilc/core/lti.h"
#include "ilc/core/transfer_function.h"
#include "ilc/design/convergence.h"
#include "ilc/studies/lti_sandbox.h"

namespace ilc::studies {
using namespace ::ilc::design;
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTs = 0.01;

// A 5 Hz servo with damping zeta, ZOH at 100 Hz.
StateSpace Servo(double wb_hz, double zeta = 0.7) {
  const double wb = 2 * kPi * wb_hz;
  return Discretize(
      ToStateSpace(TransferFunction{Eigen::VectorXd::Constant(1, wb * wb),
                                    Eigen::Vector3d(1.0, 2 * zeta * wb, wb * wb), 0.0}),
      kTs);
}

// z^-d as a discrete shift register.
StateSpace Delay(int d) {
  StateSpace s;
  s.A = Eigen::MatrixXd::Zero(d, d);
  for (int i = 1; i < d; ++i) s.A(i, i - 1) = 1.0;
  s.B = Eigen::MatrixXd::Zero(d, 1);
  s.B(0, 0) = 1.0;
  s.C = Eigen::MatrixXd::Zero(1, d);
  s.C(0, d - 1) = 1.0;
  s.D = Eigen::MatrixXd::Zero(1, 1);
  s.sample_time = kTs;
  return s;
}

// Trapezoid at rest at both ends: its kinks give the error content at
// every frequency.
Eigen::MatrixXd Reference(Eigen::Index n) {
  Eigen::MatrixXd r = Eigen::MatrixXd::Zero(n, 1);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / static_cast<double>(n);
    r(k, 0) = std::clamp(std::min(t - 0.1, 0.8 - t) * 5.0, 0.0, 1.0);
  }
  return r;
}

LtiSandboxConfig DelayedPlantConfig(const QFilterOptions& q, int trials) {
  LtiSandboxConfig config;
  config.model = Servo(5.0);
  config.plant = Series(config.model, Delay(2));  // the model does not know the delay
  config.reference = Reference(400);
  config.reference_inputs = {0};
  config.correction_inputs = {0};
  config.trials = trials;
  config.law.kind = SandboxLawKind::kPlantInverse;
  config.law.inversion.method = InversionMethod::kExact;
  config.law.q_filter = q;
  return config;
}

TEST(ConvergenceFrequency, CriterionPredictsTheTrialSequence) {
  // L P = z^-2, so |1 - L P| = |1 - exp(-j 4 pi f Ts)| = 2 |sin(2 pi f Ts)|:
  // above 1 for f > 1 / (12 Ts) = 8.3 Hz, 2 at 25 Hz.
  const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(501, 0.0, 50.0);
  QFilterOptions none;
  none.kind = QFilterKind::kNone;
  QFilterOptions lowpass;
  lowpass.kind = QFilterKind::kButterworth;
  lowpass.order = 4;
  lowpass.cutoff_hz = 1.5;
  for (const QFilterOptions& q : {none, lowpass}) {
    const LtiSandboxConfig config = DelayedPlantConfig(q, 40);
    const SerialIlcChannel channel(
        "c", PlantInverse::FromStateSpace(config.model, config.law.inversion), QFilter(q, kTs));
    const FrequencyConvergenceReport report = FrequencyConvergence(channel, {config.plant}, f);
    const LtiSandboxResult result = RunLtiSandbox(config);
    const Eigen::VectorXd& norms = result.summary.error_norms;
    ASSERT_GE(norms.size(), 20);
    if (q.kind == QFilterKind::kNone) {
      // Closed form of the factor at 25 Hz.
      EXPECT_NEAR(report.worst, 2.0, 1e-6);
      EXPECT_NEAR(report.worst_at_hz, 25.0, 0.1);
      EXPECT_FALSE(report.Converges());
      EXPECT_GT(norms(norms.size() - 1), 100.0 * norms(0)) << "Q = 1 should diverge";
    } else {
      EXPECT_TRUE(report.Converges()) << report.worst << " at " << report.worst_at_hz;
      // Converges: the change per trial shrinks geometrically and the
      // error stays bounded.
      const Eigen::Index last = norms.size() - 1;
      EXPECT_LT(std::abs(norms(last) - norms(last - 1)), 1e-6 * norms(0));
      EXPECT_LT(norms.maxCoeff(), 1.0001 * norms(0));
      EXPECT_LT(norms(last), 0.5 * norms(0));
    }
    // The sandbox reports the same factor on its 1024-point grid.
    EXPECT_NEAR(result.summary.frequency_factor, report.worst, 0.02);
  }
}

TEST(ConvergenceFrequency, GenericFormMatchesClosedForm) {
  const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(11, 0.0, 50.0);
  Eigen::VectorXcd l(11), p1(11), p2(11), q(11);
  for (Eigen::Index k = 0; k < 11; ++k) {
    const std::complex<double> z = std::polar(1.0, 2 * kPi * f(k) * kTs);
    l(k) = 1.0;
    p1(k) = 1.0 / z;  // one sample of delay: |1 - z^-1| = 2 |sin(pi f Ts)|
    p2(k) = 0.5;      // half the gain: 0.5
    q(k) = 0.9;
  }
  const FrequencyConvergenceReport report = FrequencyConvergence(f, q, l, {p1, p2});
  for (Eigen::Index k = 0; k < 11; ++k) {
    EXPECT_NEAR(report.factor(0, k), 0.9 * 2 * std::abs(std::sin(kPi * f(k) * kTs)), 1e-14);
    EXPECT_NEAR(report.factor(1, k), 0.45, 1e-14);
  }
  EXPECT_EQ(report.worst_index, 0u);
  EXPECT_NEAR(report.worst, 1.8, 1e-14);  // at Nyquist
  EXPECT_DOUBLE_EQ(report.worst_at_hz, 50.0);
  EXPECT_THROW(FrequencyConvergence(f, q, l.head(3), {p1}), std::invalid_argument);
}

TEST(ConvergenceFrequency, SampledModelsFollowTheCovarianceAndFindTheWorstCase) {
  // theta = (bandwidth in Hz, damping); the design uses the mean model.
  const Eigen::Vector2d mean(5.0, 0.7);
  Eigen::Matrix2d cov;
  cov << 0.25, 0.01, 0.01, 0.0025;
  std::vector<Eigen::VectorXd> thetas;
  ModelSamplingOptions options;
  options.count = 4000;
  options.seed = 7;
  const auto models = SampleModels(
      mean, cov, [](const Eigen::VectorXd& th) { return Servo(th(0), th(1)); }, options, &thetas);
  ASSERT_EQ(models.size(), 4000u);
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  for (const auto& th : thetas) m += th;
  m /= 4000.0;
  Eigen::Matrix2d c = Eigen::Matrix2d::Zero();
  for (const auto& th : thetas) c += (th - m) * (th - m).transpose();
  c /= 3999.0;
  // Standard errors: sqrt(var / n) for the mean, ~ var sqrt(2 / n) for the variances.
  EXPECT_NEAR(m(0), 5.0, 4 * std::sqrt(0.25 / 4000));
  EXPECT_NEAR(m(1), 0.7, 4 * std::sqrt(0.0025 / 4000));
  EXPECT_NEAR(c(0, 0), 0.25, 4 * 0.25 * std::sqrt(2.0 / 4000));
  EXPECT_NEAR(c(1, 1), 0.0025, 4 * 0.0025 * std::sqrt(2.0 / 4000));
  EXPECT_NEAR(c(0, 1), 0.01, 4 * std::sqrt(0.25 * 0.0025 / 4000) * 1.5);

  // A plant-inverse law from the mean model, Q = 1, gain 0.5: on a model
  // with a different bandwidth |1 - 0.5 L P| grows with the mismatch; the
  // worst of the set is the model with the largest mismatch.
  QFilterOptions none;
  none.kind = QFilterKind::kNone;
  PlantInverseOptions exact;
  exact.method = InversionMethod::kExact;
  SerialIlcOptions law;
  law.learning_gain = 0.5;
  const SerialIlcChannel channel("c", PlantInverse::FromStateSpace(Servo(5.0), exact),
                                 QFilter(none, kTs), law);
  const std::vector<StateSpace> few(models.begin(), models.begin() + 50);
  const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(201, 0.0, 50.0);
  const FrequencyConvergenceReport report = FrequencyConvergence(channel, few, f);
  for (std::size_t i = 0; i < few.size(); ++i) {
    EXPECT_NEAR(report.max_factor(static_cast<Eigen::Index>(i)),
                ConvergenceFactor(channel, few[i], f).max_factor, 1e-15);
  }
  EXPECT_DOUBLE_EQ(report.worst, report.max_factor.maxCoeff());
  // On the nominal model the factor is |1 - 0.5| = 0.5 at every frequency.
  EXPECT_NEAR(ConvergenceFactor(channel, Servo(5.0), f).max_factor, 0.5, 1e-9);
  EXPECT_GT(report.worst, 0.5);

  // A covariance that is not positive semidefinite is refused.
  Eigen::Matrix2d bad;
  bad << 1.0, 2.0, 2.0, 1.0;
  EXPECT_THROW(SampleModels(mean, bad, [](const Eigen::VectorXd&) { return Servo(5.0); }),
               std::invalid_argument);
}

}  // namespace
}  // namespace ilc::studies
