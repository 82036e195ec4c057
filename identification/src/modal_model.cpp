#include "ilc/identification/modal_model.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "ilc/core/errors.h"

namespace ilc::identification {
namespace {

using ::ilc::internal::Fail;

bool AllFinite(const Eigen::Ref<const Eigen::MatrixXd>& m) { return m.allFinite(); }

bool ValidCorners(const std::vector<double>& corners_hz, std::string* why) {
  for (std::size_t k = 0; k < corners_hz.size(); ++k) {
    if (!(corners_hz[k] > 0.0 && std::isfinite(corners_hz[k]))) {
      return Fail(why, internal::Concat("lowpass_hz[", k, "] = ", corners_hz[k],
                                        ", expected > 0 and finite"));
    }
  }
  return true;
}

// Columns 0, 1 of out receive F1 x, F2 x for the discrete two-state filter f.
void FilterColumns(const StateSpace& f, const Eigen::Ref<const Eigen::VectorXd>& x,
                   Eigen::Ref<Eigen::MatrixXd> out) {
  const Eigen::Matrix2d A = f.A;
  const Eigen::Vector2d B = f.B;
  const Eigen::Matrix2d C = f.C;
  const Eigen::Vector2d D = f.D;
  Eigen::Vector2d s = Eigen::Vector2d::Zero();
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    out.row(k) = (C * s + D * x(k)).transpose();
    s = A * s + B * x(k);
  }
}

// The low-pass responses L_k x_i, N x (m K), input-major.
Eigen::MatrixXd BankResponses(const std::vector<double>& corners_hz, double sample_time,
                              const Eigen::Ref<const Eigen::MatrixXd>& x) {
  const auto nk = static_cast<Eigen::Index>(corners_hz.size());
  Eigen::MatrixXd bank(x.rows(), x.cols() * nk);
  if (nk > 0) {
    const StateSpace lp = LowpassBank(corners_hz, sample_time);
    for (Eigen::Index i = 0; i < x.cols(); ++i) {
      bank.middleCols(nk * i, nk) = Simulate(lp, x.col(i));
    }
  }
  return bank;
}

struct ModeFit {
  Eigen::MatrixXd theta;  // (m (3 + K)) x p
  double cost = 0.0;
};

// Least squares of y on the regressors of the header for one mode; phi
// (N x m (3 + K)) is the caller's workspace and holds the regressors after.
ModeFit FitMode(const Eigen::Ref<const Eigen::MatrixXd>& x, const Eigen::MatrixXd& bank,
                const Eigen::Ref<const Eigen::MatrixXd>& y, double mode_hz, double damping,
                double sample_time, double ridge, Eigen::MatrixXd* phi) {
  const StateSpace f = ModeFilter(mode_hz, damping, sample_time);
  const Eigen::Index m = x.cols(), k = bank.cols() / m, per = 3 + k;
  for (Eigen::Index i = 0; i < m; ++i) {
    phi->col(per * i) = x.col(i);
    FilterColumns(f, x.col(i), phi->middleCols(per * i + 1, 2));
    phi->middleCols(per * i + 3, k) = bank.middleCols(k * i, k);
  }
  const Eigen::VectorXd scale = phi->colwise().norm().transpose().cwiseMax(1e-300);
  const Eigen::MatrixXd ps = *phi * scale.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd gram = ps.transpose() * ps;
  const Eigen::MatrixXd rhs = ps.transpose() * y;
  ModeFit r;
  const Eigen::MatrixXd ts =
      (gram + ridge * Eigen::MatrixXd::Identity(gram.rows(), gram.cols())).ldlt().solve(rhs);
  r.theta = scale.cwiseInverse().asDiagonal() * ts;
  const Eigen::MatrixXd res = y - ps * ts;
  for (Eigen::Index p = 0; p < y.cols(); ++p) {
    r.cost += res.col(p).squaredNorm() / y.col(p).squaredNorm();
  }
  return r;
}

}  // namespace

bool ModalModel::IsValid(std::string* why) const {
  const Eigen::Index p = g.rows(), m = g.cols();
  const auto nk = static_cast<Eigen::Index>(lowpass_hz.size());
  if (!(sample_time > 0.0 && std::isfinite(sample_time))) {
    return Fail(why, internal::Concat("sample_time = ", sample_time, " s, expected > 0"));
  }
  if (!(mode_hz > 0.0 && std::isfinite(mode_hz))) {
    return Fail(why, internal::Concat("mode_hz = ", mode_hz, ", expected > 0"));
  }
  if (!(damping > 0.0 && std::isfinite(damping))) {
    return Fail(why, internal::Concat("damping = ", damping, ", expected > 0"));
  }
  if (p < 1 || m < 1) {
    return Fail(why, internal::Concat("g is ", p, " x ", m, ", expected at least 1 x 1"));
  }
  if (b1.rows() != p || b1.cols() != m || b2.rows() != p || b2.cols() != m) {
    return Fail(why, internal::Concat("b1 is ", b1.rows(), " x ", b1.cols(), " and b2 ", b2.rows(),
                                      " x ", b2.cols(), ", expected ", p, " x ", m, " as g"));
  }
  if (lowpass.rows() != p || lowpass.cols() != m * nk) {
    return Fail(
        why, internal::Concat("lowpass is ", lowpass.rows(), " x ", lowpass.cols(), ", expected ",
                              p, " x ", m * nk, " (outputs x inputs * lowpass_hz.size())"));
  }
  return ValidCorners(lowpass_hz, why);
}

bool ModalModelOptions::IsValid(std::string* why) const {
  if (!(mode_min_hz > 0.0 && mode_max_hz > mode_min_hz && std::isfinite(mode_max_hz))) {
    return Fail(why, internal::Concat("need 0 < mode_min_hz < mode_max_hz, got ", mode_min_hz, ", ",
                                      mode_max_hz));
  }
  if (!(damping_min > 0.0 && damping_max > damping_min && damping_max < 1.0)) {
    return Fail(why, internal::Concat("need 0 < damping_min < damping_max < 1, got ", damping_min,
                                      ", ", damping_max));
  }
  if (coarse_frequencies < 2 || coarse_dampings < 2 || fine_frequencies < 2 || fine_dampings < 2) {
    return Fail(why, internal::Concat("grid sizes must be >= 2, got coarse_frequencies = ",
                                      coarse_frequencies, ", coarse_dampings = ", coarse_dampings,
                                      ", fine_frequencies = ", fine_frequencies,
                                      ", fine_dampings = ", fine_dampings));
  }
  if (!(ridge >= 0.0 && std::isfinite(ridge))) {
    return Fail(why, internal::Concat("ridge = ", ridge, ", expected >= 0 and finite"));
  }
  return ValidCorners(lowpass_hz, why);
}

StateSpace ModeFilter(double mode_hz, double damping, double sample_time) {
  const double w = 2.0 * std::numbers::pi * mode_hz;
  StateSpace f;
  f.A = (Eigen::Matrix2d() << 0.0, 1.0, -w * w, -2.0 * damping * w).finished();
  f.B = Eigen::Vector2d(0.0, 1.0);
  f.C = (Eigen::Matrix2d() << 0.0, w, -w * w, -2.0 * damping * w).finished();
  f.D = Eigen::Vector2d(0.0, 1.0);
  return Discretize(f, sample_time);
}

StateSpace LowpassBank(const std::vector<double>& corners_hz, double sample_time) {
  const auto k = static_cast<Eigen::Index>(corners_hz.size());
  StateSpace f;
  f.A = Eigen::MatrixXd::Zero(k, k);
  for (Eigen::Index i = 0; i < k; ++i) {
    f.A(i, i) = -2.0 * std::numbers::pi * corners_hz[static_cast<std::size_t>(i)];
  }
  f.B = -f.A.diagonal();
  f.C = Eigen::MatrixXd::Identity(k, k);
  f.D = Eigen::MatrixXd::Zero(k, 1);
  return Discretize(f, sample_time);
}

StateSpace ModalModelStateSpace(const ModalModel& model) {
  std::string why;
  ILC_CHECK_ARGUMENT(model.IsValid(&why), "ModalModelStateSpace: ", why);
  const auto k = static_cast<Eigen::Index>(model.lowpass_hz.size());
  const Eigen::Index m = model.inputs();
  const StateSpace mode = ModeFilter(model.mode_hz, model.damping, model.sample_time);
  StateSpace per_input = mode;  // outputs F1, F2, L_1 .. L_K
  if (k > 0) {
    const StateSpace bank = LowpassBank(model.lowpass_hz, model.sample_time);
    per_input = Append(mode, bank);
    // Append gives two inputs; feed both from the one signal.
    per_input.B = per_input.B * Eigen::MatrixXd::Ones(2, 1);
    per_input.D = per_input.D * Eigen::MatrixXd::Ones(2, 1);
  }
  StateSpace w = per_input;  // input-major outputs
  for (Eigen::Index i = 1; i < m; ++i) w = Append(w, per_input);
  Eigen::MatrixXd h(model.outputs(), m * (2 + k));
  for (Eigen::Index i = 0; i < m; ++i) {
    h.col((2 + k) * i) = model.b1.col(i);
    h.col((2 + k) * i + 1) = model.b2.col(i);
    if (k > 0) h.middleCols((2 + k) * i + 2, k) = model.lowpass.middleCols(k * i, k);
  }
  StateSpace s;
  s.A = w.A;
  s.B = w.B;
  s.C = h * w.C;
  s.D = model.g + h * w.D;
  s.sample_time = model.sample_time;
  return s;
}

Eigen::MatrixXd PredictModalModel(const ModalModel& model,
                                  const Eigen::Ref<const Eigen::MatrixXd>& x) {
  std::string why;
  ILC_CHECK_ARGUMENT(model.IsValid(&why), "PredictModalModel: ", why);
  ILC_CHECK_ARGUMENT(x.cols() == model.inputs(), "PredictModalModel: x has ", x.cols(),
                     " columns, the model ", model.inputs(), " inputs");
  const Eigen::Index m = model.inputs(), n = x.rows();
  const auto nk = static_cast<Eigen::Index>(model.lowpass_hz.size());
  const StateSpace f = ModeFilter(model.mode_hz, model.damping, model.sample_time);
  const Eigen::MatrixXd bank = BankResponses(model.lowpass_hz, model.sample_time, x);
  Eigen::MatrixXd y = x * model.g.transpose();
  Eigen::MatrixXd modal(n, 2);
  for (Eigen::Index i = 0; i < m; ++i) {
    FilterColumns(f, x.col(i), modal);
    y += modal.col(0) * model.b1.col(i).transpose() + modal.col(1) * model.b2.col(i).transpose();
    if (nk > 0) {
      y += bank.middleCols(nk * i, nk) * model.lowpass.middleCols(nk * i, nk).transpose();
    }
  }
  return y;
}

Eigen::VectorXd NormalizedRmsError(const Eigen::Ref<const Eigen::MatrixXd>& measured,
                                   const Eigen::Ref<const Eigen::MatrixXd>& predicted) {
  ILC_CHECK_ARGUMENT(measured.rows() == predicted.rows() && measured.cols() == predicted.cols(),
                     "NormalizedRmsError: measured is ", measured.rows(), " x ", measured.cols(),
                     ", predicted ", predicted.rows(), " x ", predicted.cols());
  Eigen::VectorXd e(measured.cols());
  for (Eigen::Index p = 0; p < measured.cols(); ++p) {
    e(p) = (measured.col(p) - predicted.col(p)).norm() / measured.col(p).norm();
  }
  return e;
}

std::string ModalModelSummary::BriefReport() const {
  std::ostringstream s;
  s << "modal model: mode " << model.mode_hz << " Hz, damping " << model.damping << ", cost "
    << cost << ", " << evaluations << " modes evaluated";
  if (at_range_limit) s << " (at a limit of the search range)";
  if (fit_nrmse.size() > 0) s << ", fit NRMSE " << fit_nrmse.transpose();
  if (validation_nrmse.size() > 0) s << ", validation NRMSE " << validation_nrmse.transpose();
  return s.str();
}

ModalModelSummary EstimateModalModel(const Eigen::Ref<const Eigen::MatrixXd>& x,
                                     const Eigen::Ref<const Eigen::MatrixXd>& y, double sample_time,
                                     const ModalModelOptions& options,
                                     const Eigen::Ref<const Eigen::MatrixXd>& x_validation,
                                     const Eigen::Ref<const Eigen::MatrixXd>& y_validation) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "EstimateModalModel: ", why);
  ILC_CHECK_ARGUMENT(sample_time > 0.0 && std::isfinite(sample_time),
                     "EstimateModalModel: sample_time = ", sample_time, " s, expected > 0");
  ILC_CHECK_ARGUMENT(options.mode_max_hz < 0.5 / sample_time,
                     "EstimateModalModel: mode_max_hz = ", options.mode_max_hz,
                     " Hz, expected below the Nyquist frequency ", 0.5 / sample_time, " Hz");
  const Eigen::Index n = x.rows(), m = x.cols(), np = y.cols();
  const auto nk = static_cast<Eigen::Index>(options.lowpass_hz.size());
  ILC_CHECK_ARGUMENT(m >= 1 && np >= 1, "EstimateModalModel: x is ", n, " x ", m, ", y ", y.rows(),
                     " x ", np, ", expected at least one input and one output column");
  ILC_CHECK_ARGUMENT(y.rows() == n, "EstimateModalModel: x has ", n, " samples (rows), y ",
                     y.rows());
  ILC_CHECK_ARGUMENT(n > m * (3 + nk), "EstimateModalModel: ", n,
                     " samples, expected more than the ", m * (3 + nk),
                     " gains per output (inputs x (3 + lowpass_hz.size()))");
  ILC_CHECK_ARGUMENT(AllFinite(x) && AllFinite(y),
                     "EstimateModalModel: x or y holds a NaN or infinite value");
  for (Eigen::Index p = 0; p < np; ++p) {
    ILC_CHECK_ARGUMENT(y.col(p).squaredNorm() > 0.0, "EstimateModalModel: output column ", p,
                       " of y is zero (nothing to fit)");
  }
  const bool validate = x_validation.size() > 0 || y_validation.size() > 0;
  if (validate) {
    ILC_CHECK_ARGUMENT(x_validation.cols() == m && y_validation.cols() == np &&
                           x_validation.rows() == y_validation.rows(),
                       "EstimateModalModel: x_validation is ", x_validation.rows(), " x ",
                       x_validation.cols(), ", y_validation ", y_validation.rows(), " x ",
                       y_validation.cols(), ", expected N' x ", m, " and N' x ", np);
  }
  const auto start = std::chrono::steady_clock::now();

  const Eigen::MatrixXd bank = BankResponses(options.lowpass_hz, sample_time, x);
  Eigen::MatrixXd phi(n, m * (3 + nk));
  ModalModelSummary summary;

  auto search = [&](double f_lo, double f_hi, double z_lo, double z_hi, int nf, int nz,
                    double* best_f, double* best_z) {
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < nf; ++i) {
      const double f = f_lo * std::pow(f_hi / f_lo, static_cast<double>(i) / (nf - 1));
      for (int j = 0; j < nz; ++j) {
        const double z = z_lo * std::pow(z_hi / z_lo, static_cast<double>(j) / (nz - 1));
        const ModeFit r = FitMode(x, bank, y, f, z, sample_time, options.ridge, &phi);
        ++summary.evaluations;
        if (r.cost < best) {
          best = r.cost;
          *best_f = f;
          *best_z = z;
        }
      }
    }
  };
  const int nf = options.coarse_frequencies, nz = options.coarse_dampings;
  double f0 = 0.0, z0 = 0.0;
  search(options.mode_min_hz, options.mode_max_hz, options.damping_min, options.damping_max, nf, nz,
         &f0, &z0);
  const double fstep = std::pow(options.mode_max_hz / options.mode_min_hz, 1.0 / (nf - 1));
  const double zstep = std::pow(options.damping_max / options.damping_min, 1.0 / (nz - 1));
  double f1 = f0, z1 = z0;
  search(std::max(f0 / fstep, options.mode_min_hz), std::min(f0 * fstep, options.mode_max_hz),
         std::max(z0 / zstep, options.damping_min), std::min(z0 * zstep, options.damping_max),
         options.fine_frequencies, options.fine_dampings, &f1, &z1);
  ILC_CHECK_ARGUMENT(f1 > 0.0 && z1 > 0.0,
                     "EstimateModalModel: no mode gave a finite cost (degenerate data)");

  const ModeFit fit = FitMode(x, bank, y, f1, z1, sample_time, options.ridge, &phi);
  ++summary.evaluations;
  ModalModel& model = summary.model;
  model.sample_time = sample_time;
  model.mode_hz = f1;
  model.damping = z1;
  model.lowpass_hz = options.lowpass_hz;
  model.g.resize(np, m);
  model.b1.resize(np, m);
  model.b2.resize(np, m);
  model.lowpass = Eigen::MatrixXd::Zero(np, m * nk);
  const Eigen::Index per = 3 + nk;
  for (Eigen::Index p = 0; p < np; ++p) {
    for (Eigen::Index i = 0; i < m; ++i) {
      model.g(p, i) = fit.theta(per * i, p);
      model.b1(p, i) = fit.theta(per * i + 1, p);
      model.b2(p, i) = fit.theta(per * i + 2, p);
      for (Eigen::Index q = 0; q < nk; ++q)
        model.lowpass(p, nk * i + q) = fit.theta(per * i + 3 + q, p);
    }
  }
  summary.cost = fit.cost;
  summary.coarse_mode_hz = f0;
  summary.coarse_damping = z0;
  summary.at_range_limit = f1 <= options.mode_min_hz || f1 >= options.mode_max_hz ||
                           z1 <= options.damping_min || z1 >= options.damping_max;
  summary.fit_nrmse = NormalizedRmsError(y, PredictModalModel(model, x));
  if (validate) {
    summary.validation_nrmse =
        NormalizedRmsError(y_validation, PredictModalModel(model, x_validation));
  }
  summary.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace ilc::identification
