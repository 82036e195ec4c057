// SosFilter: causal and forward-backward filtering against scipy.signal
// (sosfilt, sosfiltfilt, sosfilt_zi, sos2tf) and analytic properties.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <numbers>
#include <string>

#include "eigen_compare.h"
#include "filter_reference.h"
#include "ilc/core/filter.h"

// Counts heap allocations so tests can show that filtering into
// preallocated outputs allocates nothing. malloc itself is wrapped (Eigen
// allocates with malloc, operator new ends there too); not under
// AddressSanitizer, which owns malloc.
#if defined(__SANITIZE_ADDRESS__)
#define ILC_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ILC_COUNT_MALLOC 0
#endif
#endif
#if !defined(ILC_COUNT_MALLOC) && defined(__GLIBC__)
#define ILC_COUNT_MALLOC 1
#endif
#ifndef ILC_COUNT_MALLOC
#define ILC_COUNT_MALLOC 0
#endif

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

#if ILC_COUNT_MALLOC
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* malloc(std::size_t size) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
#endif

namespace {

using ilc::testing::CompareMatrices;
using ilc::testing::ElementwiseRelative;
using ilc::testing::FilterReference;
using ilc::testing::Tolerance;

const FilterReference& Ref() { return FilterReference::Get(); }

// The committed designs, rebuilt from the reference sections so these tests
// check filtering independently of the design code.
struct Design {
  ilc::SosFilter filter;
  std::string name;
};

std::vector<Design> Designs() {
  std::vector<Design> designs;
  const Eigen::MatrixXd& cases = Ref()["butter_cases"];
  for (Eigen::Index i = 0; i < cases.rows(); ++i) {
    const std::string name = "butter" + std::to_string(i);
    designs.push_back({ilc::SosFilter(Ref()[name + "/sos"], cases(i, 3)), name});
  }
  return designs;
}

TEST(SosFilter, CausalFilteringMatchesScipySosfilt) {
  const Eigen::MatrixXd& x = Ref()["signal"];
  for (const auto& d : Designs()) {
    SCOPED_TRACE(d.name);
    EXPECT_TRUE(CompareMatrices(d.filter.Filter(x), Ref()[d.name + "/sosfilt"], 1e-12,
                                Tolerance::kRelative));
  }
}

TEST(SosFilter, ForwardBackwardMatchesScipySosfiltfilt) {
  const Eigen::MatrixXd& x = Ref()["signal"];
  for (const auto& d : Designs()) {
    SCOPED_TRACE(d.name);
    EXPECT_TRUE(CompareMatrices(d.filter.FiltFilt(x), Ref()[d.name + "/sosfiltfilt"], 1e-10,
                                Tolerance::kRelative));
  }
}

TEST(SosFilter, DesignedFilterMatchesScipyEndToEnd) {
  // 5th order, 2 Hz at 1 kHz: design and zero-phase filtering together.
  const ilc::SosFilter f = ilc::ButterworthLowPass(5, 2.0, 1000.0);
  const Eigen::MatrixXd& cases = Ref()["butter_cases"];
  ASSERT_EQ(cases.row(16), Eigen::RowVector4d(0, 5, 2.0, 1000.0));
  EXPECT_TRUE(CompareMatrices(f.FiltFilt(Ref()["signal"]), Ref()["butter16/sosfiltfilt"], 1e-10,
                              Tolerance::kRelative));
  EXPECT_TRUE(CompareMatrices(f.Filter(Ref()["signal"]), Ref()["butter16/sosfilt"], 1e-12,
                              Tolerance::kRelative));
}

TEST(SosFilter, SteadyStateMatchesScipySosfiltZi) {
  for (const auto& d : Designs()) {
    SCOPED_TRACE(d.name);
    const Eigen::VectorXd zi = d.filter.SteadyStateInitialConditions();
    const Eigen::MatrixXd& ref = Ref()[d.name + "/zi"];
    EXPECT_TRUE(CompareMatrices(zi.transpose(), ref, 1e-11, Tolerance::kRelative));
  }
}

TEST(SosFilter, SteadyStateStartHasNoTransient) {
  // From zi * c a constant input c gives the constant output DcGain() * c.
  const ilc::SosFilter f = ilc::ButterworthLowPass(6, 40.0, 1000.0);
  const double c = -2.5;
  Eigen::MatrixXd state = f.SteadyStateInitialConditions() * c;
  const Eigen::MatrixXd x = Eigen::MatrixXd::Constant(500, 1, c);
  Eigen::MatrixXd y(500, 1);
  f.Filter(x, y, state);
  EXPECT_TRUE(CompareMatrices(y, Eigen::MatrixXd::Constant(500, 1, c * f.DcGain()), 1e-13));
}

TEST(SosFilter, PadOptionsMatchScipy) {
  const Eigen::MatrixXd& x = Ref()["signal"];
  const ilc::SosFilter f(ilc::ButterworthLowPass(4, 50.0, 1000.0));
  ilc::FiltFiltOptions even{ilc::PadType::kEven, -1};
  ilc::FiltFiltOptions constant{ilc::PadType::kConstant, 40};
  ilc::FiltFiltOptions none{ilc::PadType::kNone, 25};
  ilc::FiltFiltOptions odd10{ilc::PadType::kOdd, 10};
  EXPECT_TRUE(
      CompareMatrices(f.FiltFilt(x, even), Ref()["padding/even"], 1e-10, Tolerance::kRelative));
  EXPECT_TRUE(CompareMatrices(f.FiltFilt(x, constant), Ref()["padding/constant"], 1e-10,
                              Tolerance::kRelative));
  EXPECT_TRUE(
      CompareMatrices(f.FiltFilt(x, none), Ref()["padding/none"], 1e-10, Tolerance::kRelative));
  EXPECT_TRUE(
      CompareMatrices(f.FiltFilt(x, odd10), Ref()["padding/odd10"], 1e-10, Tolerance::kRelative));
}

TEST(SosFilter, DefaultPadLengthIsScipys) {
  // 3 * (2 n_sections + 1 - min(#b2 == 0, #a2 == 0)).
  EXPECT_EQ(ilc::ButterworthLowPass(4, 50.0, 1000.0).DefaultPadLength(), 15);
  EXPECT_EQ(ilc::ButterworthLowPass(5, 50.0, 1000.0).DefaultPadLength(), 18);
  EXPECT_EQ(ilc::ButterworthLowPass(1, 50.0, 1000.0).DefaultPadLength(), 6);
  EXPECT_EQ(ilc::SosFilter().DefaultPadLength(), 6);
}

TEST(SosFilter, ZeroPhaseResultOfAPassbandSineIsNotDelayed) {
  // filtfilt realises |H(f)|^2 with zero phase: a 5 Hz sine through a 4th
  // order 50 Hz low-pass comes out as |H(5 Hz)|^2 sin(w t), not shifted.
  const double fs = 1000.0, f0 = 5.0;
  const ilc::SosFilter f = ilc::ButterworthLowPass(4, 50.0, fs);
  const Eigen::Index n = 2000;
  Eigen::VectorXd x(n), expected(n);
  const double gain2 = std::norm(f.FrequencyResponse(Eigen::VectorXd::Constant(1, f0))(0));
  for (Eigen::Index i = 0; i < n; ++i) {
    const double phase = 2.0 * std::numbers::pi * f0 * static_cast<double>(i) / fs;
    x(i) = std::sin(phase);
    expected(i) = gain2 * std::sin(phase);
  }
  const Eigen::VectorXd y = f.FiltFilt(x);
  // Away from the ends (transients of the padding have decayed).
  EXPECT_TRUE(CompareMatrices(y.segment(300, n - 600), expected.segment(300, n - 600), 1e-10));
  // The causal filter, in contrast, delays: its steady state is |H| sin(w t + arg H).
  const std::complex<double> h = f.FrequencyResponse(Eigen::VectorXd::Constant(1, f0))(0);
  const Eigen::VectorXd yc = f.Filter(x);
  for (Eigen::Index i = 1000; i < n; i += 97) {
    const double phase = 2.0 * std::numbers::pi * f0 * static_cast<double>(i) / fs;
    EXPECT_NEAR(yc(i), std::abs(h) * std::sin(phase + std::arg(h)), 1e-10);
  }
  EXPECT_LT(std::arg(h), -0.05);  // a real delay, which filtfilt removed
}

TEST(SosFilter, ColumnsAreFilteredIndependently) {
  const Eigen::MatrixXd& x = Ref()["signal"];
  const ilc::SosFilter f = ilc::ButterworthHighPass(3, 30.0, 1000.0);
  const Eigen::MatrixXd y = f.FiltFilt(x), yc = f.Filter(x);
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    EXPECT_EQ(y.col(j), f.FiltFilt(x.col(j)));
    EXPECT_EQ(yc.col(j), f.Filter(x.col(j)));
  }
}

TEST(SosFilter, BlocksStepsAndInPlaceAgreeExactly) {
  const Eigen::MatrixXd& x = Ref()["signal"];
  const ilc::SosFilter f = ilc::ButterworthLowPass(5, 2.0, 1000.0);
  const Eigen::MatrixXd whole = f.Filter(x);
  // Two blocks chained through the state.
  Eigen::MatrixXd state = Eigen::MatrixXd::Zero(f.state_size(), x.cols());
  Eigen::MatrixXd blocks(x.rows(), x.cols());
  f.Filter(x.topRows(100), blocks.topRows(100), state);
  f.Filter(x.bottomRows(x.rows() - 100), blocks.bottomRows(x.rows() - 100), state);
  EXPECT_EQ(blocks, whole);
  // Sample by sample.
  state.setZero();
  Eigen::MatrixXd steps(x.rows(), x.cols());
  Eigen::VectorXd out(x.cols());
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    f.Step(x.row(i).transpose(), out, state);
    steps.row(i) = out.transpose();
  }
  EXPECT_EQ(steps, whole);
  // In place.
  Eigen::MatrixXd inplace = x;
  state.setZero();
  f.Filter(inplace, inplace, state);
  EXPECT_EQ(inplace, whole);
}

TEST(SosFilter, FilteringIntoPreallocatedOutputDoesNotAllocate) {
  if (!ILC_COUNT_MALLOC) GTEST_SKIP() << "malloc is not countable in this build";
  const Eigen::MatrixXd& x = Ref()["signal"];
  const ilc::SosFilter f = ilc::ButterworthLowPass(8, 20.0, 1000.0);
  Eigen::MatrixXd y(x.rows(), x.cols());
  Eigen::MatrixXd state = Eigen::MatrixXd::Zero(f.state_size(), x.cols());
  Eigen::VectorXd in(x.cols()), out(x.cols());
  // The counter sees allocations at all (else the zero below proves nothing).
  long before = g_allocations.load();
  { const Eigen::MatrixXd copy = x; }
  EXPECT_EQ(g_allocations.load() - before, 1);

  before = g_allocations.load();
  f.Filter(x, y, state);
  f.Filter(x.middleRows(10, 100), y.middleRows(10, 100), state);  // blocks bind without copies
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    in = x.row(i).transpose();
    f.Step(in, out, state);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  // The returning overloads allocate per call, not per sample.
  before = g_allocations.load();
  const Eigen::MatrixXd z = f.FiltFilt(x);
  EXPECT_LE(g_allocations.load() - before, 5);
}

TEST(SosFilter, ToTransferFunctionMatchesScipySos2tf) {
  for (const auto& d : Designs()) {
    if (!Ref().Has(d.name + "/sos2tf_b")) continue;
    SCOPED_TRACE(d.name);
    const ilc::TransferFunctionFilter tf = d.filter.ToTransferFunction();
    EXPECT_TRUE(
        ElementwiseRelative(tf.numerator().transpose(), Ref()[d.name + "/sos2tf_b"], 1e-12));
    EXPECT_TRUE(
        ElementwiseRelative(tf.denominator().transpose(), Ref()[d.name + "/sos2tf_a"], 1e-12));
    EXPECT_EQ(tf.sample_rate_hz(), d.filter.sample_rate_hz());
  }
}

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

TEST(SosFilter, MisuseIsReportedWithSizes) {
  const ilc::SosFilter f = ilc::ButterworthLowPass(5, 2.0, 1000.0);
  EXPECT_EQ(Message([&] { f.FiltFilt(Eigen::VectorXd::Zero(18)); }),
            "SosFilter::FiltFilt: the signal has 18 samples but must have more than the pad length "
            "18 (use a longer signal or a smaller FiltFiltOptions::pad_length)");
  EXPECT_NO_THROW(f.FiltFilt(Eigen::VectorXd::Zero(19)));
  EXPECT_EQ(Message([&] {
              f.FiltFilt(Eigen::VectorXd::Zero(19), {ilc::PadType::kOdd, 30});
            }),
            "SosFilter::FiltFilt: the signal has 19 samples but must have more than the pad length "
            "30 (use a longer signal or a smaller FiltFiltOptions::pad_length)");
  EXPECT_EQ(Message([&] {
              f.FiltFilt(Eigen::VectorXd::Zero(19), {ilc::PadType::kOdd, -2});
            }),
            "SosFilter::FiltFilt: pad_length must be >= 0 (or -1 for the default), got -2");
  EXPECT_EQ(Message([&] {
              f.FiltFilt(Eigen::VectorXd::Zero(0), {ilc::PadType::kNone, -1});
            }),
            "SosFilter::FiltFilt: the signal has 0 samples but must have more than the pad length "
            "0 (use a longer signal or a smaller FiltFiltOptions::pad_length)");
  Eigen::MatrixXd x(10, 2), y(10, 3), state(6, 2), bad_state(4, 2);
  x.setZero();
  EXPECT_EQ(Message([&] { f.Filter(x, y, state); }),
            "SosFilter::Filter: output is 10x3 but the input is 10x2");
  Eigen::MatrixXd y2(10, 2);
  EXPECT_EQ(Message([&] { f.Filter(x, y2, bad_state); }),
            "SosFilter::Filter: state is 4x2 but must be 6x2 (state_size() x channels)");
  Eigen::VectorXd out(2);
  EXPECT_EQ(Message([&] { f.Step(Eigen::VectorXd::Zero(2), out, bad_state); }),
            "SosFilter::Step: state is 4x2 but must be 6x2");
}

TEST(SosFilter, BadSectionsAreRejected) {
  EXPECT_EQ(Message([] { ilc::SosFilter(Eigen::MatrixXd::Zero(2, 5), 100.0); }),
            "SosFilter: sections must be n x 6 with n >= 1 (rows [b0 b1 b2 a0 a1 a2]), got 2x5");
  Eigen::MatrixXd sos(2, 6);
  sos << 1, 0, 0, 1, 0, 0, 1, 0, 0, 0, 1, 0;
  EXPECT_EQ(Message([&] { ilc::SosFilter(sos, 100.0); }), "SosFilter: section 1 has a0 == 0");
  sos(1, 3) = 2.0;
  EXPECT_EQ(Message([&] { ilc::SosFilter(sos, 0.0); }),
            "SosFilter: sample_rate_hz must be finite and > 0, got 0");
  sos(0, 1) = NAN;
  EXPECT_EQ(Message([&] { ilc::SosFilter(sos, 100.0); }),
            "SosFilter: sections contain a non-finite entry");
  // An integrator section has no steady state.
  Eigen::MatrixXd integrator(1, 6);
  integrator << 1, 0, 0, 1, -1, 0;
  const ilc::SosFilter i(integrator, 100.0);
  EXPECT_EQ(Message([&] { i.SteadyStateInitialConditions(); }),
            "SosFilter: section 0 has a pole at z = 1 (1 + a1 + a2 == 0): no steady state");
  EXPECT_THROW(i.FiltFilt(Eigen::VectorXd::Zero(20)), std::invalid_argument);
}

TEST(SosFilter, SectionsAreNormalisedByA0) {
  Eigen::MatrixXd sos(1, 6);
  sos << 2, 1, 0, 4, -2, 1;
  const ilc::SosFilter f(sos, 10.0);
  EXPECT_EQ(f.sections(), (Eigen::MatrixXd(1, 6) << 0.5, 0.25, 0, 1, -0.5, 0.25).finished());
  EXPECT_DOUBLE_EQ(f.DcGain(), 3.0 / 3.0);
}

}  // namespace
