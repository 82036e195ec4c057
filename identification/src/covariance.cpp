#include "covariance_internal.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <limits>

namespace ilc::identification::internal {

bool GaussNewtonCovariance(ceres::Problem* problem, const double* z, int P,
                           ceres::CovarianceAlgorithmType algorithm, int num_threads,
                           Eigen::MatrixXd* cov_z) {
  ceres::Covariance::Options co;
  co.algorithm_type = algorithm;
  co.num_threads = num_threads;
  if (algorithm == ceres::DENSE_SVD) co.null_space_rank = 0;
  ceres::Covariance covariance(co);
  const std::vector<std::pair<const double*, const double*>> blocks{{z, z}};
  if (!covariance.Compute(blocks, problem)) return false;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(P, P);
  covariance.GetCovarianceBlock(z, z, c.data());
  *cov_z = c;
  return cov_z->allFinite();
}

bool NullSpaceCovariance(const ceres::CRSMatrix& jacobian, const std::vector<int>& free, int P,
                         Eigen::MatrixXd* cov_z, int* null_dimension) {
  const Eigen::Index cols = jacobian.num_cols;
  const auto pf = static_cast<Eigen::Index>(free.size());
  if (cols < pf || pf == 0) return false;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(cols, cols);
  {
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(jacobian.num_rows, cols);
    for (int row = 0; row < jacobian.num_rows; ++row) {
      for (int q = jacobian.rows[static_cast<std::size_t>(row)];
           q < jacobian.rows[static_cast<std::size_t>(row) + 1]; ++q) {
        J(row, jacobian.cols[static_cast<std::size_t>(q)]) = jacobian.values[static_cast<std::size_t>(q)];
      }
    }
    H.selfadjointView<Eigen::Lower>().rankUpdate(J.transpose());
    H = H.selfadjointView<Eigen::Lower>();
  }
  if (!H.allFinite()) return false;
  Eigen::VectorXd d = H.diagonal().cwiseMax(0.0).cwiseSqrt();
  for (Eigen::Index j = 0; j < cols; ++j) d[j] = d[j] > 0.0 ? 1.0 / d[j] : 1.0;
  const Eigen::MatrixXd Hs = d.asDiagonal() * H * d.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Hs);
  if (eig.info() != Eigen::Success) return false;
  const Eigen::VectorXd& lambda = eig.eigenvalues();
  const double largest = lambda.cwiseAbs().maxCoeff();
  if (!(largest > 0.0)) return false;
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(cols);
  int nulls = 0;
  for (Eigen::Index k = 0; k < cols; ++k) {
    if (lambda[k] > 1e-12 * largest) {
      inv[k] = 1.0 / lambda[k];
      continue;
    }
    ++nulls;
    if (eig.eigenvectors().col(k).head(pf).norm() > 1e-6) return false;
  }
  const Eigen::MatrixXd V = eig.eigenvectors().topRows(pf);
  const Eigen::MatrixXd c = d.head(pf).asDiagonal() * (V * inv.asDiagonal() * V.transpose()) *
                            d.head(pf).asDiagonal();
  cov_z->setZero(P, P);
  for (Eigen::Index a = 0; a < pf; ++a) {
    for (Eigen::Index b = 0; b < pf; ++b) (*cov_z)(free[static_cast<std::size_t>(a)], free[static_cast<std::size_t>(b)]) = c(a, b);
  }
  if (null_dimension != nullptr) *null_dimension = nulls;
  return cov_z->allFinite();
}

std::vector<double> AutoregressiveAutocovariance(const std::vector<double>& acov, Eigen::Index n,
                                                 int max_order, int max_lag) {
  const double g0 = acov.front();
  if (!(g0 > 0.0)) return {0.0};
  max_order = std::min<int>(max_order, static_cast<int>(acov.size()) - 1);
  std::vector<double> phi, best_phi;
  double err = g0, best_aic = static_cast<double>(n) * std::log(g0);
  for (int p = 1; p <= max_order; ++p) {
    double k = acov[static_cast<std::size_t>(p)];
    for (int i = 1; i < p; ++i) k -= phi[static_cast<std::size_t>(i - 1)] * acov[static_cast<std::size_t>(p - i)];
    k /= err;
    std::vector<double> next(static_cast<std::size_t>(p));
    for (int i = 1; i < p; ++i) {
      next[static_cast<std::size_t>(i - 1)] =
          phi[static_cast<std::size_t>(i - 1)] - k * phi[static_cast<std::size_t>(p - i - 1)];
    }
    next[static_cast<std::size_t>(p - 1)] = k;
    phi = next;
    err *= 1.0 - k * k;
    if (!(err > 0.0)) break;
    const double aic = static_cast<double>(n) * std::log(err) + 2.0 * p;
    if (aic < best_aic) {
      best_aic = aic;
      best_phi = phi;
    }
  }
  const auto p = static_cast<int>(best_phi.size());
  std::vector<double> gamma(acov.begin(), acov.begin() + p + 1);
  for (int l = p + 1; l <= max_lag; ++l) {
    double g = 0.0;
    for (int i = 1; i <= p; ++i) g += best_phi[static_cast<std::size_t>(i - 1)] * gamma[static_cast<std::size_t>(l - i)];
    if (std::abs(g) < 1e-3 * g0) break;
    gamma.push_back(g);
  }
  return gamma;
}

bool ColoredNoiseCovariance(const SandwichInputs& in, Eigen::MatrixXd* cov_z, int* bandwidth_used) {
  const int P = in.parameters, O = in.outputs;
  const int bandwidth = in.bandwidth;
  const ceres::CRSMatrix& crs = *in.jacobian;
  const std::vector<double>& residuals = *in.residuals;
  const std::vector<ResidualRow>& origin = *in.origin;
  const std::vector<int>& free = in.free;
  const Eigen::Index priors = in.prior_rows;
  const auto pf = static_cast<Eigen::Index>(free.size());
  const auto rows = static_cast<Eigen::Index>(residuals.size());
  if (priors + static_cast<Eigen::Index>(origin.size()) != rows || crs.num_cols < pf) return false;
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(crs.values.size());
  for (int row = 0; row < crs.num_rows; ++row) {
    for (int q = crs.rows[static_cast<std::size_t>(row)]; q < crs.rows[static_cast<std::size_t>(row) + 1]; ++q) {
      triplets.emplace_back(row, crs.cols[static_cast<std::size_t>(q)], crs.values[static_cast<std::size_t>(q)]);
    }
  }
  const Eigen::Index cols = crs.num_cols;
  Eigen::SparseMatrix<double> J(rows, cols);
  J.setFromTriplets(triplets.begin(), triplets.end());
  const Eigen::Map<const Eigen::VectorXd> r(residuals.data(), rows);
  const Eigen::SparseMatrix<double> H = Eigen::SparseMatrix<double>(J.transpose()) * J;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::MatrixXd X = ldlt.solve(Eigen::MatrixXd::Identity(cols, pf));  // H^-1 E_z
  if (ldlt.info() != Eigen::Success || !X.allFinite()) return false;
  const Eigen::MatrixXd M = J * X;  // d z / d (residual row), rows x pf

  // Per experiment and output channel: the influence rows (samples x pf)
  // and the output residuals (samples x O). Continuity and prior rows carry
  // no noise of the data.
  const std::size_t ne = in.samples.size();
  std::vector<std::vector<Eigen::MatrixXd>> influence(ne);
  std::vector<Eigen::MatrixXd> residual(ne);
  for (std::size_t e = 0; e < ne; ++e) {
    influence[e].assign(O, Eigen::MatrixXd::Zero(in.samples[e], pf));
    residual[e] = Eigen::MatrixXd::Zero(in.samples[e], O);
  }
  for (Eigen::Index t = priors; t < rows; ++t) {
    const auto& o = origin[static_cast<std::size_t>(t - priors)];
    if (o.sample < 0) continue;
    influence[o.experiment][static_cast<std::size_t>(o.channel)].row(o.sample) = M.row(t);
    residual[o.experiment](o.sample, o.channel) = r[t];
  }
  // Pooled residual autocovariances: the channels' cross-covariance at lag
  // 0, each channel's autocovariance beyond it (the sample values up to a
  // given window, else its autoregressive model's; file comment).
  Eigen::Index n_total = 0, n_min = std::numeric_limits<Eigen::Index>::max();
  for (Eigen::Index n : in.samples) {
    n_total += n;
    n_min = std::min(n_min, n);
  }
  const int max_lag = static_cast<int>(std::max<Eigen::Index>(1, n_min / 4));
  constexpr int kMaxOrder = 20;
  const int sample_lags = std::min(bandwidth > 0 ? bandwidth : kMaxOrder, max_lag);
  std::vector<Eigen::MatrixXd> acov;
  for (int l = 0; l <= sample_lags; ++l) {
    Eigen::MatrixXd R = Eigen::MatrixXd::Zero(O, O);
    for (const Eigen::MatrixXd& E : residual) {
      const Eigen::Index n = E.rows();
      if (l < n) R += E.bottomRows(n - l).transpose() * E.topRows(n - l);
    }
    acov.push_back(R / static_cast<double>(n_total));
  }
  std::vector<std::vector<double>> channel(static_cast<std::size_t>(O));
  int L = 0;
  for (int c = 0; c < O; ++c) {
    std::vector<double> a;
    for (const Eigen::MatrixXd& R : acov) a.push_back(R(c, c));
    auto& g = channel[static_cast<std::size_t>(c)];
    g = bandwidth > 0 ? a : AutoregressiveAutocovariance(a, n_total, kMaxOrder, max_lag);
    L = std::max(L, static_cast<int>(g.size()) - 1);
  }
  // E[r_{k,c} r_{k-l,d}].
  auto R_at = [&](int l, int c, int d) {
    if (l == 0) return acov.front()(c, d);
    if (c != d) return 0.0;
    const auto& g = channel[static_cast<std::size_t>(c)];
    return l < static_cast<int>(g.size()) ? g[static_cast<std::size_t>(l)] : 0.0;
  };
  // Omega = sum_e sum_k sum_{|l| <= L} M_k^T R(l) M_{k-l}, rectangular window.
  Eigen::MatrixXd omega = Eigen::MatrixXd::Zero(pf, pf);
  for (const std::vector<Eigen::MatrixXd>& I : influence) {
    const Eigen::Index n = I.front().rows();
    for (int l = 0; l <= L && l < n; ++l) {
      Eigen::MatrixXd S = Eigen::MatrixXd::Zero(pf, pf);
      for (int c = 0; c < O; ++c) {
        for (int d = 0; d < O; ++d) {
          const double R = R_at(l, c, d);
          if (R == 0.0) continue;
          S += R * I[static_cast<std::size_t>(c)].bottomRows(n - l).transpose() *
               I[static_cast<std::size_t>(d)].topRows(n - l);
        }
      }
      omega += l == 0 ? S : Eigen::MatrixXd(S + S.transpose());
    }
  }
  // Prior rows: unit variance, independent of the data.
  for (Eigen::Index t = 0; t < priors; ++t) omega += M.row(t).transpose() * M.row(t);
  // The rectangular window can leave a slightly indefinite estimate; keep
  // the positive part.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(omega);
  if (eig.info() != Eigen::Success) return false;
  omega = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).asDiagonal() *
          eig.eigenvectors().transpose();
  cov_z->setZero(P, P);
  for (Eigen::Index i = 0; i < pf; ++i) {
    for (Eigen::Index j = 0; j < pf; ++j) {
      (*cov_z)(free[static_cast<std::size_t>(i)], free[static_cast<std::size_t>(j)]) = omega(i, j);
    }
  }
  *bandwidth_used = L;
  return cov_z->allFinite();
}
void FinishEstimates(const ParameterSet& set, bool covariance_requested, EstimatedParameters* r) {
  const Eigen::VectorXd& p = r->estimates;
  const auto P = static_cast<int>(p.size());
  r->std = Eigen::VectorXd::Zero(P);
  if (r->covariance_ok) r->covariance_ok = r->covariance.allFinite();
  if (r->covariance_ok) {
    r->std = r->covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
    r->correlation = Eigen::MatrixXd::Zero(P, P);
    for (int i = 0; i < P; ++i) {
      for (int j = 0; j < P; ++j) {
        if (r->std[i] > 0.0 && r->std[j] > 0.0) {
          r->correlation(i, j) = r->covariance(i, j) / (r->std[i] * r->std[j]);
        }
      }
    }
  } else if (covariance_requested) {
    for (int i : set.FreeIndices()) r->std[i] = std::numeric_limits<double>::quiet_NaN();
  }
  r->parameters.clear();
  for (int i = 0; i < P; ++i) {
    const ParameterSpec& s = set.at(i);
    ParameterEstimate pe;
    pe.name = s.name;
    pe.unit = s.unit;
    pe.estimate = p[i];
    pe.std = r->std[i];
    pe.fixed = s.fixed;
    const double tol = 1e-9 * std::max(std::abs(p[i]), s.EffectiveScale());
    pe.at_bound = !s.fixed && (std::abs(p[i] - s.lower) <= tol || std::abs(p[i] - s.upper) <= tol);
    r->parameters.push_back(pe);
  }
}

Eigen::VectorXd SegmentSpread(const Eigen::Ref<const Eigen::MatrixXd>& segment_estimates) {
  const Eigen::Index m = segment_estimates.rows();
  if (m < 2) return Eigen::VectorXd::Constant(segment_estimates.cols(), std::numeric_limits<double>::quiet_NaN());
  const Eigen::RowVectorXd mean = segment_estimates.colwise().mean();
  const Eigen::MatrixXd d = segment_estimates.rowwise() - mean;
  const Eigen::VectorXd var = d.colwise().squaredNorm().transpose() / static_cast<double>(m - 1);
  return (var / static_cast<double>(m)).cwiseSqrt();
}

}  // namespace ilc::identification::internal
