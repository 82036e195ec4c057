// Butterworth design and zero/pole pairing against scipy.signal.butter and
// closed-form properties of the Butterworth response.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <string>

#include "eigen_compare.h"
#include "filter_reference.h"
#include "ilc/core/filter.h"

namespace {

using ilc::testing::CompareMatrices;
using ilc::testing::ElementwiseRelative;
using ilc::testing::FilterReference;
using ilc::testing::Tolerance;

struct Case {
  ilc::ButterworthSpec spec;
  std::string name;
};

std::vector<Case> Cases() {
  const Eigen::MatrixXd& c = FilterReference::Get()["butter_cases"];
  std::vector<Case> cases;
  for (Eigen::Index i = 0; i < c.rows(); ++i) {
    ilc::ButterworthSpec spec;
    spec.band = c(i, 0) == 0 ? ilc::FilterBand::kLowPass : ilc::FilterBand::kHighPass;
    spec.order = static_cast<int>(c(i, 1));
    spec.cutoff_hz = c(i, 2);
    spec.sample_rate_hz = c(i, 3);
    cases.push_back({spec, "butter" + std::to_string(i)});
  }
  return cases;
}

std::string Describe(const ilc::ButterworthSpec& s) {
  return std::string(s.band == ilc::FilterBand::kLowPass ? "low" : "high") + " order " +
         std::to_string(s.order) + " fc " + std::to_string(s.cutoff_hz) + " fs " +
         std::to_string(s.sample_rate_hz);
}

TEST(Butterworth, SectionsMatchScipyEntryByEntry) {
  const auto cases = Cases();
  ASSERT_EQ(cases.size(), 22u);
  for (const auto& c : cases) {
    SCOPED_TRACE(Describe(c.spec));
    const ilc::SosFilter f = ilc::DesignButterworth(c.spec);
    EXPECT_EQ(f.num_sections(), (c.spec.order + 1) / 2);
    // Every coefficient to 1e-12 relative, including the tiny gain of the
    // 8th-order 2 Hz / 1 kHz low-pass (b0 ~ 1e-19); exact zeros stay exact.
    EXPECT_TRUE(ElementwiseRelative(f.sections(), FilterReference::Get()[c.name + "/sos"], 1e-12));
  }
}

TEST(Butterworth, FrequencyResponseMatchesScipySosfreqz) {
  for (const auto& c : Cases()) {
    SCOPED_TRACE(Describe(c.spec));
    const ilc::SosFilter f = ilc::DesignButterworth(c.spec);
    const Eigen::MatrixXd& ref = FilterReference::Get()[c.name + "/freqz"];
    const Eigen::VectorXcd h = f.FrequencyResponse(ref.col(0));
    Eigen::MatrixXd ours(h.size(), 2);
    ours << h.real(), h.imag();
    EXPECT_TRUE(CompareMatrices(ours, ref.rightCols(2), 1e-10, Tolerance::kRelative));
  }
}

// |H(f)|^2 = 1 / (1 + (tan(pi f / fs) / tan(pi fc / fs))^(+-2n)): the
// bilinear image of the analog Butterworth magnitude.
double ClosedFormMagnitude(const ilc::ButterworthSpec& s, double f) {
  const double ratio = std::tan(std::numbers::pi * f / s.sample_rate_hz) /
                       std::tan(std::numbers::pi * s.cutoff_hz / s.sample_rate_hz);
  const double e = s.band == ilc::FilterBand::kLowPass ? 2.0 * s.order : -2.0 * s.order;
  return 1.0 / std::sqrt(1.0 + std::pow(ratio, e));
}

TEST(Butterworth, MagnitudeFollowsClosedFormAndIsHalfPowerAtCutoff) {
  for (const auto& c : Cases()) {
    SCOPED_TRACE(Describe(c.spec));
    const ilc::SosFilter f = ilc::DesignButterworth(c.spec);
    const double fs = c.spec.sample_rate_hz;
    Eigen::VectorXd freqs = Eigen::VectorXd::LinSpaced(37, 0.01 * fs, 0.49 * fs);
    const Eigen::VectorXd mag = f.FrequencyResponse(freqs).cwiseAbs();
    for (Eigen::Index i = 0; i < freqs.size(); ++i) {
      EXPECT_NEAR(mag(i), ClosedFormMagnitude(c.spec, freqs(i)), 1e-12) << "f = " << freqs(i);
    }
    // The coefficients themselves carry rounding of about eps relative to
    // |1 + a1 + a2| ~ 1e-4 for poles this near z = 1 (5th order, 2 Hz at
    // 1 kHz), so the realised gains are exact to ~1e-12, not to eps.
    const Eigen::VectorXd fc = Eigen::VectorXd::Constant(1, c.spec.cutoff_hz);
    EXPECT_NEAR(std::abs(f.FrequencyResponse(fc)(0)), 1.0 / std::sqrt(2.0), 1e-10);
    if (c.spec.band == ilc::FilterBand::kLowPass) {
      EXPECT_NEAR(f.DcGain(), 1.0, 1e-10);
      EXPECT_NEAR(std::abs(f.FrequencyResponse(Eigen::VectorXd::Constant(1, 0.5 * fs))(0)), 0.0,
                  1e-12);
    } else {
      EXPECT_NEAR(f.DcGain(), 0.0, 1e-15);
      EXPECT_NEAR(std::abs(f.FrequencyResponse(Eigen::VectorXd::Constant(1, 0.5 * fs))(0)), 1.0,
                  1e-12);
    }
  }
}

// The poles of each section (roots of z^2 + a1 z + a2) are the bilinear
// images of analog poles on the circle of radius w_a = 2 fs tan(pi fc / fs).
TEST(Butterworth, SectionPolesLieOnTheAnalogCircle) {
  const ilc::ButterworthSpec spec{5, 2.0, 1000.0, ilc::FilterBand::kLowPass};
  const ilc::SosFilter f = ilc::DesignButterworth(spec);
  const double two_fs = 2.0 * spec.sample_rate_hz;
  const double wa = two_fs * std::tan(std::numbers::pi * spec.cutoff_hz / spec.sample_rate_hz);
  int count = 0;
  for (Eigen::Index s = 0; s < f.num_sections(); ++s) {
    const double a1 = f.sections()(s, 4), a2 = f.sections()(s, 5);
    const std::complex<double> disc = std::sqrt(std::complex<double>(a1 * a1 - 4.0 * a2));
    for (const std::complex<double> z : {(-a1 + disc) / 2.0, (-a1 - disc) / 2.0}) {
      if (std::abs(z) == 0.0) continue;  // the padding pole of the odd order
      const std::complex<double> s_analog = two_fs * (z - 1.0) / (z + 1.0);
      EXPECT_NEAR(std::abs(s_analog) / wa, 1.0, 1e-9);
      EXPECT_LT(s_analog.real(), 0.0);
      ++count;
    }
  }
  EXPECT_EQ(count, 5);
}

TEST(Butterworth, OddOrderPairsOriginZeroLikeScipy) {
  // At fc = 2 Hz the zero at the origin is nearer the worst complex poles
  // than z = -1, so it is paired with them: section 2 numerator [1 1 0].
  const ilc::SosFilter f = ilc::ButterworthLowPass(5, 2.0, 1000.0);
  EXPECT_EQ(f.sections().row(2).head<3>(), Eigen::RowVector3d(1.0, 1.0, 0.0));
  EXPECT_EQ(f.sections().row(1).head<3>(), Eigen::RowVector3d(1.0, 2.0, 1.0));
  EXPECT_EQ(f.sections()(0, 5), 0.0);
}

std::string DesignError(const ilc::ButterworthSpec& spec) {
  try {
    ilc::DesignButterworth(spec);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

TEST(Butterworth, InvalidArgumentsAreNamed) {
  using B = ilc::FilterBand;
  EXPECT_EQ(DesignError({0, 10.0, 100.0, B::kLowPass}),
            "Butterworth design: order must be >= 1, got 0");
  EXPECT_EQ(DesignError({2, 60.0, 100.0, B::kLowPass}),
            "Butterworth design: cutoff_hz = 60 must be < the Nyquist frequency 50 Hz (half of "
            "sample_rate_hz)");
  EXPECT_EQ(DesignError({2, 50.0, 100.0, B::kHighPass}),
            "Butterworth design: cutoff_hz = 50 must be < the Nyquist frequency 50 Hz (half of "
            "sample_rate_hz)");
  EXPECT_EQ(DesignError({2, 0.0, 100.0, B::kLowPass}),
            "Butterworth design: cutoff_hz must be > 0, got 0");
  EXPECT_EQ(DesignError({2, NAN, 100.0, B::kLowPass}),
            "Butterworth design: cutoff_hz must be finite, got nan");
  EXPECT_EQ(DesignError({2, 10.0, -1.0, B::kLowPass}),
            "Butterworth design: sample_rate_hz must be finite and > 0, got -1");
  EXPECT_EQ(DesignError({2, 10.0, INFINITY, B::kLowPass}),
            "Butterworth design: sample_rate_hz must be finite and > 0, got inf");
  std::string why;
  EXPECT_TRUE((ilc::ButterworthSpec{3, 10.0, 100.0, B::kLowPass}.IsValid(&why)));
  EXPECT_FALSE(ilc::ButterworthSpec{}.IsValid(&why));
  EXPECT_EQ(why, "sample_rate_hz must be finite and > 0, got 0");
}

TEST(ZpkToSos, PairsConjugatesAndPutsGainFirst) {
  // H(z) = 3 (1 - 0.5 z^-1) / ((1 - 0.9 e^{j0.2} z^-1)(1 - 0.9 e^{-j0.2} z^-1)(1 - 0.2 z^-1))
  const std::complex<double> p = std::polar(0.9, 0.2);
  Eigen::VectorXcd zeros(1), poles(3);
  zeros << 0.5;
  poles << p, 0.2, std::conj(p);
  const ilc::SosFilter f = ilc::ZpkToSos(zeros, poles, 3.0, 10.0);
  ASSERT_EQ(f.num_sections(), 2);
  // scipy.signal.zpk2sos([0.5], [p, 0.2, conj(p)], 3): the complex pair
  // (nearest the unit circle) last, with the zero nearest to it (0.5) and
  // one at the origin; the real pole first with two zeros at the origin.
  Eigen::MatrixXd expected(2, 6);
  expected << 3.0, 0.0, 0.0, 1.0, -0.2, 0.0,  //
      1.0, -0.5, 0.0, 1.0, -2.0 * p.real(), std::norm(p);
  EXPECT_TRUE(CompareMatrices(f.sections(), expected, 1e-15));
  // The response equals the factored form.
  const std::complex<double> q = std::polar(1.0, -2.0 * std::numbers::pi * 1.3 / 10.0);
  const std::complex<double> h =
      3.0 * (1.0 - 0.5 * q) / ((1.0 - p * q) * (1.0 - std::conj(p) * q) * (1.0 - 0.2 * q));
  EXPECT_NEAR(std::abs(f.FrequencyResponse(Eigen::VectorXd::Constant(1, 1.3))(0) - h), 0.0, 1e-14);
}

TEST(ZpkToSos, RejectsUnpairedComplexValues) {
  Eigen::VectorXcd zeros(0), poles(2);
  poles << std::complex<double>(0.5, 0.1), std::complex<double>(0.5, 0.2);
  try {
    ilc::ZpkToSos(zeros, poles, 1.0, 1.0);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "ZpkToSos: the poles contain the complex value 0.5+0.1j without its conjugate");
  }
  poles << std::complex<double>(0.5, -0.1), 0.3;
  try {
    ilc::ZpkToSos(zeros, poles, 1.0, 1.0);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "ZpkToSos: the poles contain the complex value 0.5-0.1j without its conjugate");
  }
}

TEST(ZpkToSos, EmptyIsAPureGain) {
  const ilc::SosFilter f = ilc::ZpkToSos(Eigen::VectorXcd(0), Eigen::VectorXcd(0), 2.5, 1.0);
  EXPECT_EQ(f.sections(), (Eigen::MatrixXd(1, 6) << 2.5, 0, 0, 1, 0, 0).finished());
}

}  // namespace
