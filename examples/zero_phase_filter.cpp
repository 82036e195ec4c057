// Zero-phase low-pass filtering of a measured signal read from a log.
//
// A 5 s log sampled at 1 kHz holds a joint position q (rad): a 0.5 Hz
// motion plus white measurement noise. The program writes it as a CSV log
// (ilc::WriteLog), reads it back as a user's file would be read
// (ilc::ReadLog), and smooths q with the 5th-order, 2 Hz Butterworth
// low-pass of the paper's Q filter, run forward and backward
// (SosFilter::FiltFilt, like scipy's sosfiltfilt): magnitude |H|^2 and no
// phase lag. For comparison the same filter is run once, causally: it
// removes the same noise but delays the motion.
//
// Usage: example_zero_phase_filter [log.csv]   (default: zero_phase_filter_log.csv)

#include <Eigen/Core>
#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>

#include "ilc/core/filter.h"
#include "ilc/io/log.h"

namespace {
double Rms(const Eigen::Ref<const Eigen::VectorXd>& x) {
  return std::sqrt(x.squaredNorm() / static_cast<double>(x.size()));
}
}  // namespace

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : "zero_phase_filter_log.csv";
  const double fs = 1000.0;  // Hz
  const Eigen::Index samples = 5000;

  // The "measurement": q = 0.2 sin(2 pi 0.5 t) rad plus 2 mrad RMS noise
  // (a fixed seed, so every run prints the same numbers).
  ilc::Log log = ilc::Log::WithUniformTime(samples, 1.0 / fs);
  Eigen::VectorXd clean(samples), noisy(samples);
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 2e-3);
  for (Eigen::Index i = 0; i < samples; ++i) {
    const double t = static_cast<double>(i) / fs;
    clean(i) = 0.2 * std::sin(2.0 * std::numbers::pi * 0.5 * t);
    noisy(i) = clean(i) + noise(rng);
  }
  log.AddColumn("q_1", "rad", noisy);
  ilc::WriteLog(path, log);  // atomic: a complete file or none
  std::printf("wrote %s (%ld samples, columns t[s], q_1[rad])\n", path.c_str(),
              static_cast<long>(samples));

  // Read it back. ReadLog checks the header, the numbers and the uniform
  // time column, and reports faults with file, line and column.
  const ilc::Log measured = ilc::ReadLog(path);
  const double sample_time = measured.SampleTime();
  const Eigen::VectorXd q = measured.Column("q_1");

  // 5th-order Butterworth at 2 Hz: three second-order sections.
  const ilc::SosFilter lowpass = ilc::ButterworthLowPass(5, 2.0, 1.0 / sample_time);
  std::printf("filter: %ld sections, |H(2 Hz)| = %.4f, |H(10 Hz)| = %.2e\n",
              static_cast<long>(lowpass.num_sections()),
              std::abs(lowpass.FrequencyResponse(Eigen::Vector2d(2.0, 10.0))(0)),
              std::abs(lowpass.FrequencyResponse(Eigen::Vector2d(2.0, 10.0))(1)));

  // Zero phase (forward-backward) and causal (forward only). The signal is
  // extended at both ends by odd reflection before filtering; scipy's
  // default extension (18 samples for these sections) is far too short
  // for a 2 Hz filter at 1 kHz (it settles in about a second), so the start
  // transient shows in the result. 1.5 s of extension removes it.
  const Eigen::VectorXd short_pad = lowpass.FiltFilt(q);
  ilc::FiltFiltOptions long_pad;
  long_pad.pad_length = 1500;
  const Eigen::VectorXd smooth = lowpass.FiltFilt(q, long_pad);
  const Eigen::VectorXd causal = lowpass.Filter(q);

  // Errors against the clean motion over the middle 3 s: near the ends the
  // extension reflects the noise of the end samples, which the filter turns
  // into a slow transient of that size; the causal filter must also settle.
  const Eigen::Index begin = 1000, length = 3000;
  auto middle = [&](const Eigen::VectorXd& x) { return Rms((x - clean).segment(begin, length)); };
  const double noise_rms = middle(q), smooth_rms = middle(smooth), causal_rms = middle(causal);
  std::printf(
      "zero-phase RMS error, default %d-sample extension: %.3e rad (whole log), "
      "%d samples: %.3e rad (whole log)\n",
      lowpass.DefaultPadLength(), Rms(short_pad - clean), long_pad.pad_length, Rms(smooth - clean));
  std::printf("RMS error over 1..4 s: raw %.3e rad, zero-phase %.3e rad, causal %.3e rad\n",
              noise_rms, smooth_rms, causal_rms);

  // The causal filter's phase lag at 0.5 Hz, as a delay in ms, from the
  // filter's frequency response: -arg H / (2 pi f).
  const std::complex<double> h = lowpass.FrequencyResponse(Eigen::VectorXd::Constant(1, 0.5))(0);
  std::printf("causal delay at 0.5 Hz: %.1f ms; zero-phase delay: 0 ms\n",
              -std::arg(h) / (2.0 * std::numbers::pi * 0.5) * 1e3);

  // Self-check: zero-phase filtering removes most of the noise (white noise
  // over 500 Hz keeps ~ sqrt(1.9 / 500) = 1/16 of its RMS through |H|^2,
  // whose noise bandwidth is ~1.9 Hz) and beats the causal filter, whose
  // lag dominates its error.
  const double reduction = noise_rms / smooth_rms;
  const bool ok = reduction > 8.0 && smooth_rms < causal_rms / 10.0;
  std::printf(
      "check: noise RMS fell from %.3e to %.3e rad (factor %.1f > 8), "
      "zero-phase error below causal / 10: %s\n",
      noise_rms, smooth_rms, reduction, ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
