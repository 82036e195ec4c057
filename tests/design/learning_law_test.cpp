// The LearningLaw implementations against independent computations: the
// gradient law against a dense G^T e built from impulse responses, the PD
// law against a loop over samples written here (and its matrix against the
// same loop applied to unit vectors), the norm-optimal adapter against
// NormOptimalIlc called directly on supervectors (and, with Q = I and no
// input weights, against the dense least-squares solution), the serial law
// against SerialIlc called directly; bad arguments are refused naming the
// argument.
#include "ilc/design/learning_law.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <string>

#include "eigen_compare.h"
#include "ilc/core/lti.h"

namespace ilc::design {
namespace {

using ilc::testing::CompareMatrices;
using ilc::testing::Tolerance;

StateSpace Discrete(Eigen::MatrixXd a, Eigen::MatrixXd b, Eigen::MatrixXd c, Eigen::MatrixXd d,
                    double ts = 0.01) {
  StateSpace sys;
  sys.A = std::move(a);
  sys.B = std::move(b);
  sys.C = std::move(c);
  sys.D = std::move(d);
  sys.sample_time = ts;
  return sys;
}

// A 2-input, 2-output plant of relative degree 1.
StateSpace Mimo() {
  Eigen::MatrixXd a(3, 3), b(3, 2), c(2, 3);
  a << 0.9, 0.1, 0.0, -0.1, 0.8, 0.05, 0.0, 0.0, 0.7;
  b << 1.0, 0.0, 0.2, 0.5, 0.0, 1.0;
  c << 1.0, 0.0, 0.5, 0.0, 1.0, -0.3;
  return Discrete(a, b, c, Eigen::MatrixXd::Zero(2, 2));
}

// The dense lifted G (sample-major) of a MIMO system by simulating unit
// impulses on each input channel at each sample (independent of lifted.h).
Eigen::MatrixXd DenseByImpulses(const StateSpace& sys, Eigen::Index n) {
  const Eigen::Index m = sys.inputs(), p = sys.outputs();
  Eigen::MatrixXd g(n * p, n * m);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index l = 0; l < m; ++l) {
      Eigen::MatrixXd u = Eigen::MatrixXd::Zero(n, m);
      u(i, l) = 1.0;
      const Eigen::MatrixXd y = Simulate(sys, u);
      for (Eigen::Index k = 0; k < n; ++k) g.block(k * p, i * m + l, p, 1) = y.row(k).transpose();
    }
  }
  return g;
}

Eigen::MatrixXd Signal(Eigen::Index n, Eigen::Index c, double phase) {
  Eigen::MatrixXd x(n, c);
  for (Eigen::Index k = 0; k < n; ++k) {
    for (Eigen::Index i = 0; i < c; ++i) {
      x(k, i) = std::sin(0.17 * static_cast<double>(k) + phase + static_cast<double>(i)) +
                0.1 * static_cast<double>(i);
    }
  }
  return x;
}

// Expects `f` to throw std::invalid_argument whose message contains `text`.
template <typename F>
void ExpectRefused(F f, const std::string& text) {
  try {
    f();
    ADD_FAILURE() << "not refused; expected a message with '" << text << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

TEST(LearningLaw, SupervectorIsTheRowsStacked) {
  Eigen::MatrixXd x(3, 2);
  x << 1, 2, 3, 4, 5, 6;
  const Eigen::VectorXd v = ToSupervector(x);
  EXPECT_TRUE(CompareMatrices(v, Eigen::VectorXd::LinSpaced(6, 1.0, 6.0), 0.0));
  EXPECT_TRUE(CompareMatrices(FromSupervector(v, 3, 2), x, 0.0));
  ExpectRefused([&] { FromSupervector(v, 4, 2); }, "expected N c");
}

TEST(LearningLaw, SupervectorIntoStorageIsTheRowsStackedInPlace) {
  Eigen::MatrixXd x(3, 2);
  x << 1, 2, 3, 4, 5, 6;
  Eigen::VectorXd v(6);
  const double* v_storage = v.data();
  ToSupervector(x, &v);
  EXPECT_TRUE(CompareMatrices(v, Eigen::VectorXd::LinSpaced(6, 1.0, 6.0), 0.0));
  EXPECT_EQ(v.data(), v_storage);  // written in place, not reallocated
  Eigen::MatrixXd back(3, 2);
  const double* back_storage = back.data();
  FromSupervector(v, 3, 2, &back);
  EXPECT_TRUE(CompareMatrices(back, x, 0.0));
  EXPECT_EQ(back.data(), back_storage);
  Eigen::MatrixXd other;  // empty: resized
  FromSupervector(v, 2, 3, &other);
  EXPECT_TRUE(CompareMatrices(other, FromSupervector(v, 2, 3), 0.0));
  ExpectRefused([&] { FromSupervector(v, 4, 2, &back); }, "expected N c");
}

TEST(LearningLaw, GradientIsTheDenseTransposeTimesTheError) {
  const Eigen::Index n = 30;
  const StateSpace plant = Mimo();
  GradientLaw law(LiftedSystem(plant, n), GradientLawOptions{0.3});
  EXPECT_STREQ(law.name(), "gradient");
  EXPECT_EQ(law.inputs(), 2);
  EXPECT_EQ(law.outputs(), 2);
  const Eigen::MatrixXd u = Signal(n, 2, 0.0), e = Signal(n, 2, 1.0);
  Eigen::MatrixXd next;
  const LearningLawSummary s = law.Update(u, e, Eigen::MatrixXd(), &next);
  EXPECT_EQ(s.status, LearningLawSummary::Status::kUpdated);
  EXPECT_FALSE(s.norm_optimal.has_value());
  const Eigen::MatrixXd g = DenseByImpulses(plant, n);
  const Eigen::VectorXd expected = ToSupervector(u) + 0.3 * g.transpose() * ToSupervector(e);
  EXPECT_TRUE(CompareMatrices(ToSupervector(next), expected, 1e-12, Tolerance::kRelative));
  // In place: u_next may be u_j itself.
  Eigen::MatrixXd in_place = u;
  law.Update(in_place, e, Eigen::MatrixXd(), &in_place);
  EXPECT_TRUE(CompareMatrices(in_place, next, 0.0));
}

TEST(LearningLaw, PdIsTheSampleLoopWithPreview) {
  const Eigen::Index n = 25, c = 2, p = 3;
  PdLawOptions options;
  options.kp = Eigen::MatrixXd(c, p);
  options.kp << 0.5, -0.2, 0.1, 0.3, 0.7, -0.4;
  options.kd = Eigen::MatrixXd(c, p);
  options.kd << 0.05, 0.0, 0.2, -0.1, 0.3, 0.0;
  options.preview = 2;
  ASSERT_TRUE(options.IsValid(nullptr));
  PdLaw law(options);
  EXPECT_EQ(law.inputs(), c);
  EXPECT_EQ(law.outputs(), p);
  const Eigen::MatrixXd u = Signal(n, c, 0.3), e = Signal(n, p, 2.0);
  Eigen::MatrixXd next;
  law.Update(u, e, Eigen::MatrixXd(), &next);
  // u_{j+1}[k] = u_j[k] + Kp e[k+d] + Kd (e[k+d] - e[k+d-1]), element by element.
  Eigen::MatrixXd expected = u;
  for (Eigen::Index k = 0; k + 2 < n; ++k) {
    for (Eigen::Index l = 0; l < c; ++l) {
      for (Eigen::Index q = 0; q < p; ++q) {
        expected(k, l) +=
            options.kp(l, q) * e(k + 2, q) + options.kd(l, q) * (e(k + 2, q) - e(k + 1, q));
      }
    }
  }
  EXPECT_TRUE(CompareMatrices(next, expected, 1e-14));
  // The last d rows are unchanged.
  EXPECT_TRUE(CompareMatrices(next.bottomRows(2), u.bottomRows(2), 0.0));
  // The lifted matrix is the same map on supervectors.
  const Eigen::SparseMatrix<double> l = PdLawMatrix(options, n);
  ASSERT_EQ(l.rows(), n * c);
  ASSERT_EQ(l.cols(), n * p);
  const Eigen::VectorXd du = l * ToSupervector(e);
  EXPECT_TRUE(CompareMatrices(du, ToSupervector(expected - u), 1e-14));
}

TEST(LearningLaw, NormOptimalAdapterEqualsNormOptimalIlcDirectly) {
  const Eigen::Index n = 40;
  const StateSpace plant = Mimo();
  const LiftedSystem lifted(plant, n);
  NormOptimalLawOptions options;
  options.weights.Q = Weight::Diagonal(Eigen::Vector2d(1.0, 2.0));
  options.weights.S = Weight::Diagonal(Eigen::Vector2d(0.1, 0.05));
  options.weights.R = Weight::Diagonal(Eigen::Vector2d(0.01, 0.0));
  const Eigen::MatrixXd u = Signal(n, 2, 0.5), e = Signal(n, 2, 1.5);
  for (NormOptimalBackend backend :
       {NormOptimalBackend::kRiccati, NormOptimalBackend::kCholmod,
        NormOptimalBackend::kDenseReference, NormOptimalBackend::kIpopt}) {
    SCOPED_TRACE(ToString(backend));
    options.solver.backend = backend;
    NormOptimalLaw law(lifted, options);
    EXPECT_EQ(law.setup().backend, backend);
    Eigen::MatrixXd next;
    const LearningLawSummary s = law.Update(u, e, Eigen::MatrixXd(), &next);
    ASSERT_TRUE(s.norm_optimal.has_value());
    EXPECT_EQ(s.status, LearningLawSummary::Status::kUpdated) << s.BriefReport();
    NormOptimalIlc direct(options.solver);
    direct.Setup(lifted, options.weights);
    Eigen::VectorXd expected;
    const NormOptimalSummary d = direct.Update(ToSupervector(u), ToSupervector(e), &expected);
    EXPECT_EQ(s.norm_optimal->termination, d.termination);
    EXPECT_EQ(s.norm_optimal->iterations, d.iterations);
    EXPECT_TRUE(CompareMatrices(ToSupervector(next), expected, 0.0));
  }
}

TEST(LearningLaw, ReweightEqualsASetupWithTheNewWeights) {
  const Eigen::Index n = 30;
  const LiftedSystem lifted(Mimo(), n);
  NormOptimalLawOptions options;
  options.weights.Q = Weight::Diagonal(Eigen::Vector2d(1.0, 3.0));
  options.weights.S = Weight::Diagonal(Eigen::Vector2d::Constant(1e-3));
  NormOptimalLaw law(lifted, options);
  NormOptimalWeights heavier = options.weights;
  heavier.S = Weight::Diagonal(Eigen::Vector2d::Constant(1.0));
  law.Reweight(heavier);
  const Eigen::MatrixXd u = Signal(n, 2, 0.4), e = Signal(n, 2, 2.2);
  Eigen::MatrixXd next;
  law.Update(u, e, Eigen::MatrixXd(), &next);
  NormOptimalIlc direct(options.solver);
  direct.Setup(lifted, heavier);
  Eigen::VectorXd expected;
  direct.Update(ToSupervector(u), ToSupervector(e), &expected);
  EXPECT_TRUE(CompareMatrices(ToSupervector(next), expected, 0.0));
  // A heavier S changes the step: not the first law's answer.
  NormOptimalLaw light(lifted, options);
  Eigen::MatrixXd light_next;
  light.Update(u, e, Eigen::MatrixXd(), &light_next);
  EXPECT_GT((light_next - next).norm(), 1e-3 * light_next.norm());
}

TEST(LearningLaw, NormOptimalWithoutInputWeightsIsTheDenseLeastSquaresStep) {
  // Q = I, S = R = 0: du minimises |e - G du|^2 over the free inputs
  // u[0..N-2] (relative degree 1); the dense solve here uses G from impulses.
  const Eigen::Index n = 20;
  const StateSpace plant = Mimo();
  NormOptimalLawOptions options;
  options.weights.Q = Weight::Diagonal(Eigen::Vector2d::Ones());
  NormOptimalLaw law(LiftedSystem(plant, n), options);
  const Eigen::MatrixXd u = Eigen::MatrixXd::Zero(n, 2), e = Signal(n, 2, 0.7);
  Eigen::MatrixXd next;
  law.Update(u, e, Eigen::MatrixXd(), &next);
  const Eigen::MatrixXd g = DenseByImpulses(plant, n);
  const Eigen::MatrixXd gf = g.block(2, 0, 2 * (n - 1), 2 * (n - 1));
  const Eigen::VectorXd ef = ToSupervector(e).tail(2 * (n - 1));
  Eigen::VectorXd expected = Eigen::VectorXd::Zero(2 * n);
  expected.head(2 * (n - 1)) = gf.colPivHouseholderQr().solve(ef);
  EXPECT_TRUE(CompareMatrices(ToSupervector(next), expected, 1e-8, Tolerance::kRelative));
}

TEST(LearningLaw, ConstrainedNormOptimalNeedsTheMeasuredOutput) {
  const Eigen::Index n = 20;
  NormOptimalLawOptions options;
  options.solver.backend = NormOptimalBackend::kIpopt;
  options.weights.Q = Weight::Diagonal(Eigen::Vector2d::Ones());
  options.weights.S = Weight::Diagonal(Eigen::Vector2d::Constant(1e-3));
  options.constraints.y_max = Eigen::Vector2d::Constant(0.8);
  NormOptimalLaw law(LiftedSystem(Mimo(), n), options);
  EXPECT_TRUE(law.NeedsOutput());
  const Eigen::MatrixXd u = Eigen::MatrixXd::Zero(n, 2), e = Signal(n, 2, 0.2);
  Eigen::MatrixXd next;
  ExpectRefused([&] { law.Update(u, e, Eigen::MatrixXd(), &next); }, "y_j is 0x0");
  // With y_j (here y_j = 0) the predicted output y_j + G du respects y_max.
  const LearningLawSummary s = law.Update(u, e, Eigen::MatrixXd::Zero(n, 2), &next);
  ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
  ASSERT_TRUE(s.norm_optimal.has_value());
  EXPECT_EQ(s.norm_optimal->backend, NormOptimalBackend::kIpopt);
  const Eigen::MatrixXd y = Simulate(Mimo(), next);
  EXPECT_LE(y.maxCoeff(), 0.8 + 1e-6);
  // Constraints on another backend are refused by name.
  options.solver.backend = NormOptimalBackend::kRiccati;
  std::string why;
  EXPECT_FALSE(options.IsValid(2, 2, n, &why));
  EXPECT_NE(why.find("constraints need backend ipm or ipopt, got riccati"), std::string::npos) << why;
}

TEST(LearningLaw, SerialAdapterEqualsSerialIlcDirectly) {
  const StateSpace plant =
      Discrete(Eigen::MatrixXd::Constant(1, 1, 0.9), Eigen::MatrixXd::Constant(1, 1, 0.5),
               Eigen::MatrixXd::Identity(1, 1), Eigen::MatrixXd::Zero(1, 1), 1e-3);
  PlantInverseOptions inversion;
  QFilterOptions q;
  q.order = 2;
  q.cutoff_hz = 50.0;
  std::vector<SerialIlcChannel> channels;
  channels.emplace_back("a", PlantInverse::FromStateSpace(plant, inversion), QFilter(q, 1e-3),
                        SerialIlcOptions{LearningOrder::kFilterBeforeLearning, 0.8, 0.0, 0.0});
  channels.emplace_back("b", PlantInverse::FromStateSpace(plant, inversion), QFilter(q, 1e-3),
                        SerialIlcOptions{LearningOrder::kFilterAfterLearning, 0.5, 0.0, 0.0});
  const SerialIlc direct(channels);
  SerialLaw law{SerialIlc(channels)};
  EXPECT_EQ(law.inputs(), 2);
  EXPECT_EQ(law.outputs(), 2);
  const Eigen::MatrixXd u = Signal(200, 2, 0.1), e = Signal(200, 2, 0.9);
  Eigen::MatrixXd next;
  law.Update(u, e, Eigen::MatrixXd(), &next);
  EXPECT_TRUE(CompareMatrices(next, direct.Update(u, e), 0.0));
  // Channel b by hand: Q [u + g L e].
  const Eigen::VectorXd b =
      channels[1].q_filter().Apply(u.col(1) + 0.5 * channels[1].learning_filter().Apply(e.col(1)));
  EXPECT_TRUE(CompareMatrices(next.col(1), b, 1e-12, Tolerance::kRelative));
}

TEST(LearningLaw, BadArgumentsAreRefusedByName) {
  const Eigen::Index n = 10;
  GradientLaw law(LiftedSystem(Mimo(), n), GradientLawOptions{0.1});
  Eigen::MatrixXd next;
  const Eigen::MatrixXd ok = Eigen::MatrixXd::Zero(n, 2);
  ExpectRefused([&] { law.Update(Eigen::MatrixXd::Zero(n, 3), ok, Eigen::MatrixXd(), &next); },
                "u_j is 10x3");
  ExpectRefused([&] { law.Update(Eigen::MatrixXd::Zero(n + 1, 2), ok, Eigen::MatrixXd(), &next); },
                "u_j is 11x2, expected 10 x 2");
  ExpectRefused([&] { law.Update(ok, Eigen::MatrixXd::Zero(n, 1), Eigen::MatrixXd(), &next); },
                "e_j is 10x1");
  Eigen::MatrixXd nan = ok;
  nan(3, 1) = std::nan("");
  ExpectRefused([&] { law.Update(ok, nan, Eigen::MatrixXd(), &next); }, "e_j holds NaN");
  ExpectRefused([&] { law.Update(nan, ok, Eigen::MatrixXd(), &next); }, "u_j holds NaN");
  ExpectRefused([&] { law.Update(ok, ok, Eigen::MatrixXd(), nullptr); }, "u_next is null");
  ExpectRefused([&] { law.Update(ok, ok, Eigen::MatrixXd::Zero(2, 2), &next); }, "y_j is 2x2");
  // Options.
  ExpectRefused([&] { GradientLaw(LiftedSystem(Mimo(), n), GradientLawOptions{0.0}); },
                "step must be finite and > 0");
  PdLawOptions pd;
  ExpectRefused([&] { PdLaw{pd}; }, "kp must not be empty");
  pd.kp = Eigen::MatrixXd::Ones(2, 2);
  pd.kd = Eigen::MatrixXd::Ones(2, 3);
  ExpectRefused([&] { PdLaw{pd}; }, "kd is 2x3 and kp 2x2");
  pd.kd.resize(0, 0);
  pd.preview = 0;
  ExpectRefused([&] { PdLaw{pd}; }, "preview must be >= 1");
  NormOptimalLawOptions no;
  ExpectRefused([&] { NormOptimalLaw(LiftedSystem(Mimo(), n), no); }, "weights.Q");
}

}  // namespace
}  // namespace ilc::design
