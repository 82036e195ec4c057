// ilc::core LTI functions against scipy.signal / numpy reference data made by
// tests/core/data/make_lti_reference.py.
#include <gtest/gtest.h>

#include <algorithm>
#include <complex>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "eigen_compare.h"
#include "ilc/core/lti.h"
#include "ilc/core/transfer_function.h"

namespace ilc {
namespace {

using ::ilc::testing::CompareMatrices;
using ::ilc::testing::Tolerance;
using Json = nlohmann::json;

const Json& Reference() {
  static const Json data = [] {
    std::ifstream in(std::string(ILC_TEST_DATA_DIR) + "/lti_reference.json");
    EXPECT_TRUE(in.good()) << "cannot open lti_reference.json";
    return Json::parse(in);
  }();
  return data;
}

Eigen::MatrixXd ToMatrix(const Json& rows) {
  const auto r = static_cast<Eigen::Index>(rows.size());
  const auto c = r == 0 ? 0 : static_cast<Eigen::Index>(rows[0].size());
  Eigen::MatrixXd M(r, c);
  for (Eigen::Index i = 0; i < r; ++i) {
    for (Eigen::Index j = 0; j < c; ++j) M(i, j) = rows[i][j].get<double>();
  }
  return M;
}

Eigen::VectorXd ToVector(const Json& values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) v(i) = values[i].get<double>();
  return v;
}

Eigen::VectorXcd ToComplexVector(const Json& values) {
  Eigen::VectorXcd v(static_cast<Eigen::Index>(values.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    v(i) = {values[i][0].get<double>(), values[i][1].get<double>()};
  }
  return v;
}

StateSpace ToSystem(const Json& j) {
  StateSpace sys;
  sys.A = ToMatrix(j["A"]);
  sys.B = ToMatrix(j["B"]);
  sys.C = ToMatrix(j["C"]);
  sys.D = ToMatrix(j["D"]);
  sys.sample_time = j["sample_time"].get<double>();
  return sys;
}

// Sorts by real part, then imaginary part, so that two computations of the
// same set of roots can be compared entry by entry.
Eigen::VectorXcd Sorted(Eigen::VectorXcd v) {
  std::sort(v.data(), v.data() + v.size(), [](std::complex<double> a, std::complex<double> b) {
    if (std::abs(a.real() - b.real()) > 1e-9 * std::max(1.0, std::abs(a)))
      return a.real() < b.real();
    return a.imag() < b.imag();
  });
  return v;
}

::testing::AssertionResult SameRoots(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b,
                                     double tol) {
  if (a.size() != b.size()) {
    return ::testing::AssertionFailure() << a.size() << " roots vs " << b.size();
  }
  const Eigen::VectorXcd sa = Sorted(a), sb = Sorted(b);
  for (Eigen::Index i = 0; i < sa.size(); ++i) {
    if (std::abs(sa(i) - sb(i)) > tol * std::max(1.0, std::abs(sb(i)))) {
      return ::testing::AssertionFailure() << "root " << i << ": " << sa(i) << " vs " << sb(i);
    }
  }
  return ::testing::AssertionSuccess();
}

// |a - b| <= tol * max(1, max|b|): relative for large entries, absolute
// near zero (an all-zero D has no scale of its own).
::testing::AssertionResult Near(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double tol) {
  const double scale = b.size() == 0 ? 1.0 : std::max(1.0, b.cwiseAbs().maxCoeff());
  return CompareMatrices(a, b, tol * scale);
}

void ExpectSameSystem(const StateSpace& a, const StateSpace& b, double tol) {
  EXPECT_TRUE(Near(a.A, b.A, tol)) << "A";
  EXPECT_TRUE(Near(a.B, b.B, tol)) << "B";
  EXPECT_TRUE(Near(a.C, b.C, tol)) << "C";
  EXPECT_TRUE(Near(a.D, b.D, tol)) << "D";
  EXPECT_DOUBLE_EQ(a.sample_time, b.sample_time);
}

TEST(LtiReference, DiscretizeMatchesScipyCont2Discrete) {
  const Json& cases = Reference()["discretize"];
  ASSERT_FALSE(cases.empty());
  for (const Json& c : cases) {
    SCOPED_TRACE(c["name"].get<std::string>() +
                 " Ts=" + std::to_string(c["sample_time"].get<double>()));
    const StateSpace sys = ToSystem(c["system"]);
    const double Ts = c["sample_time"].get<double>();
    ExpectSameSystem(Discretize(sys, Ts, {.method = DiscretizationMethod::kZeroOrderHold}),
                     ToSystem(c["zoh"]), 1e-14);
    ExpectSameSystem(Discretize(sys, Ts, {.method = DiscretizationMethod::kTustin}),
                     ToSystem(c["bilinear"]), 1e-14);
  }
}

TEST(LtiReference, ContinuousFromDiscreteInvertsScipyDiscretization) {
  for (const Json& c : Reference()["discretize"]) {
    SCOPED_TRACE(c["name"].get<std::string>());
    const StateSpace sys = ToSystem(c["system"]);
    ExpectSameSystem(
        ContinuousFromDiscrete(ToSystem(c["zoh"]), DiscretizationMethod::kZeroOrderHold), sys,
        1e-11);
    ExpectSameSystem(ContinuousFromDiscrete(ToSystem(c["bilinear"]), DiscretizationMethod::kTustin),
                     sys, 1e-11);
  }
}

TEST(LtiReference, StateSpaceToTransferFunctionMatchesScipySs2tf) {
  for (const Json& c : Reference()["ss2tf"]) {
    SCOPED_TRACE(c["name"].get<std::string>());
    const TransferFunction tf = ToTransferFunction(ToSystem(c["system"]));
    EXPECT_TRUE(
        CompareMatrices(tf.numerator, ToVector(c["numerator"]), 1e-13, Tolerance::kRelative));
    EXPECT_TRUE(
        CompareMatrices(tf.denominator, ToVector(c["denominator"]), 1e-13, Tolerance::kRelative));
  }
}

TEST(LtiReference, TransferFunctionToStateSpaceMatchesScipyTf2ss) {
  for (const Json& c : Reference()["tf2ss"]) {
    SCOPED_TRACE(c["name"].get<std::string>());
    TransferFunction tf;
    tf.numerator = ToVector(c["numerator"]);
    tf.denominator = ToVector(c["denominator"]);
    ExpectSameSystem(ToStateSpace(tf), ToSystem(c["system"]), 1e-14);
  }
}

TEST(LtiReference, FrequencyResponseMatchesScipyFreqresp) {
  const Json& cases = Reference()["freqresp"];
  ASSERT_FALSE(cases.empty());
  for (const Json& c : cases) {
    const StateSpace sys = ToSystem(c["system"]);
    SCOPED_TRACE(c["name"].get<std::string>() + (sys.IsDiscrete() ? " discrete" : " continuous"));
    const Eigen::VectorXd f = ToVector(c["frequencies_hz"]);
    const std::vector<Eigen::MatrixXcd> G = FrequencyResponse(sys, f);
    ASSERT_EQ(G.size(), static_cast<std::size_t>(f.size()));
    for (Eigen::Index k = 0; k < f.size(); ++k) {
      // scipy evaluates ss2tf polynomials (about 1e-9 relative); numpy's
      // solve with (sI - A) is accurate to round-off.
      const Eigen::MatrixXd re = ToMatrix(c["response_re"][k]), im = ToMatrix(c["response_im"][k]);
      const double scale = std::max(1.0, std::hypot(re.norm(), im.norm()));
      EXPECT_TRUE(CompareMatrices(G[k].real(), re, 1e-8 * scale)) << "f = " << f(k);
      EXPECT_TRUE(CompareMatrices(G[k].imag(), im, 1e-8 * scale)) << "f = " << f(k);
      EXPECT_TRUE(CompareMatrices(G[k].real(), ToMatrix(c["solve_re"][k]), 1e-13 * scale))
          << "f = " << f(k);
      EXPECT_TRUE(CompareMatrices(G[k].imag(), ToMatrix(c["solve_im"][k]), 1e-13 * scale))
          << "f = " << f(k);
    }
  }
}

TEST(LtiReference, TransferFunctionResponseAgreesWithStateSpaceResponse) {
  for (const Json& c : Reference()["freqresp"]) {
    const StateSpace sys = ToSystem(c["system"]);
    if (sys.inputs() != 1 || sys.outputs() != 1) continue;
    const Eigen::VectorXd f = ToVector(c["frequencies_hz"]);
    const Eigen::VectorXcd g = FrequencyResponse(ToTransferFunction(sys), f);
    const std::vector<Eigen::MatrixXcd> G = FrequencyResponse(sys, f);
    for (Eigen::Index k = 0; k < f.size(); ++k) {
      EXPECT_NEAR(std::abs(g(k) - G[k](0, 0)), 0.0, 1e-11 * std::max(1.0, std::abs(G[k](0, 0))));
    }
  }
}

TEST(LtiReference, SimulateMatchesScipyDlsim) {
  for (const Json& c : Reference()["dlsim"]) {
    SCOPED_TRACE(c["name"].get<std::string>());
    const StateSpace sys = ToSystem(c["system"]);
    Eigen::VectorXd x_final;
    const Eigen::MatrixXd y = Simulate(sys, ToMatrix(c["u"]), ToVector(c["x0"]), &x_final);
    EXPECT_TRUE(CompareMatrices(y, ToMatrix(c["y"]), 1e-14, Tolerance::kRelative));
    EXPECT_TRUE(CompareMatrices(x_final, ToVector(c["x_final"]), 1e-14, Tolerance::kRelative));
  }
}

TEST(LtiReference, MarkovParametersMatchScipyDimpulse) {
  for (const Json& c : Reference()["markov"]) {
    SCOPED_TRACE(c["name"].get<std::string>());
    const int K = c["K"].get<int>();
    const std::vector<Eigen::MatrixXd> h = MarkovParameters(ToSystem(c["system"]), K);
    ASSERT_EQ(h.size(), static_cast<std::size_t>(K) + 1);
    for (int k = 0; k <= K; ++k) {
      EXPECT_TRUE(CompareMatrices(h[static_cast<std::size_t>(k)], ToMatrix(c["h"][k]), 1e-13,
                                  Tolerance::kRelative))
          << "k = " << k;
    }
  }
}

TEST(LtiReference, PolesAndZerosMatchNumpy) {
  for (const Json& c : Reference()["poles_zeros"]) {
    SCOPED_TRACE(c["name"].get<std::string>());
    const StateSpace sys = ToSystem(c["system"]);
    EXPECT_TRUE(SameRoots(Poles(sys), ToComplexVector(c["poles"]), 1e-12));
    EXPECT_TRUE(SameRoots(Zeros(sys), ToComplexVector(c["zeros"]), 1e-11));
    if (sys.inputs() == 1 && sys.outputs() == 1) {
      // The SISO route through the transfer function numerator.
      TransferFunction tf = ToTransferFunction(sys);
      EXPECT_TRUE(SameRoots(Zeros(tf), ToComplexVector(c["zeros"]), 1e-11));
      EXPECT_TRUE(SameRoots(Poles(tf), ToComplexVector(c["poles"]), 1e-12));
    }
  }
}

}  // namespace
}  // namespace ilc
