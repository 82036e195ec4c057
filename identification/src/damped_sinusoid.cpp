#include "ilc/identification/damped_sinusoid.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "ilc/core/errors.h"

namespace ilc::identification {
namespace {

using ::ilc::internal::Fail;

// The regressors of the file comment at (f, zeta).
void Regressors(const Eigen::Ref<const Eigen::VectorXd>& t, double f, double z,
                Eigen::MatrixXd* phi) {
  const double w = 2.0 * std::numbers::pi * f;
  const double wd = w * std::sqrt(1.0 - z * z);
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    const double decay = std::exp(-z * w * t(k));
    (*phi)(k, 0) = decay * std::cos(wd * t(k));
    (*phi)(k, 1) = decay * std::sin(wd * t(k));
    (*phi)(k, 2) = 1.0;
    (*phi)(k, 3) = t(k);
  }
}

}  // namespace

bool DampedSinusoidOptions::IsValid(std::string* why) const {
  if (!(f_min_hz > 0.0 && f_max_hz > f_min_hz && std::isfinite(f_max_hz))) {
    return Fail(why,
                internal::Concat("need 0 < f_min_hz < f_max_hz, got ", f_min_hz, ", ", f_max_hz));
  }
  if (!(damping_min > 0.0 && damping_max > damping_min && damping_max < 1.0)) {
    return Fail(why, internal::Concat("need 0 < damping_min < damping_max < 1, got ", damping_min,
                                      ", ", damping_max));
  }
  if (frequencies < 2 || dampings < 2) {
    return Fail(why, internal::Concat("grid sizes must be >= 2, got frequencies = ", frequencies,
                                      ", dampings = ", dampings));
  }
  return true;
}

std::string DampedSinusoidFit::BriefReport() const {
  std::ostringstream s;
  s << "damped sinusoid: " << frequency_hz << " Hz, damping " << damping << ", cost " << cost
    << ", " << evaluations << " grid points";
  if (at_range_limit) s << " (at a limit of the grid)";
  return s.str();
}

DampedSinusoidFit FitDampedSinusoid(const Eigen::Ref<const Eigen::VectorXd>& t,
                                    const Eigen::Ref<const Eigen::VectorXd>& y,
                                    const DampedSinusoidOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "FitDampedSinusoid: ", why);
  ILC_CHECK_ARGUMENT(t.size() == y.size(), "FitDampedSinusoid: t has ", t.size(), " samples, y ",
                     y.size());
  ILC_CHECK_ARGUMENT(t.size() >= 5, "FitDampedSinusoid: ", t.size(),
                     " samples, expected at least 5 (4 coefficients)");
  ILC_CHECK_ARGUMENT(t.allFinite() && y.allFinite(),
                     "FitDampedSinusoid: t or y holds a NaN or infinite value");
  const Eigen::Index m = t.size();
  Eigen::MatrixXd phi(m, 4);
  DampedSinusoidFit fit;
  double best = std::numeric_limits<double>::infinity();
  const double f_step = (options.f_max_hz - options.f_min_hz) / (options.frequencies - 1);
  const double z_ratio = options.damping_max / options.damping_min;
  int best_i = 0, best_j = 0;
  for (int i = 0; i < options.frequencies; ++i) {
    const double f = options.f_min_hz + f_step * i;
    for (int j = 0; j < options.dampings; ++j) {
      const double z =
          options.damping_min * std::pow(z_ratio, j / static_cast<double>(options.dampings - 1));
      Regressors(t, f, z, &phi);
      const Eigen::Vector4d c = (phi.transpose() * phi).ldlt().solve(phi.transpose() * y);
      const double cost = (y - phi * c).squaredNorm();
      ++fit.evaluations;
      if (cost < best) {
        best = cost;
        fit.frequency_hz = f;
        fit.damping = z;
        fit.coefficients = c;
        fit.cost = cost;
        best_i = i;
        best_j = j;
      }
    }
  }
  ILC_CHECK_ARGUMENT(std::isfinite(best),
                     "FitDampedSinusoid: no grid point gave a finite residual (degenerate data)");
  fit.at_range_limit = best_i == 0 || best_i == options.frequencies - 1 || best_j == 0 ||
                       best_j == options.dampings - 1;
  return fit;
}

}  // namespace ilc::identification
