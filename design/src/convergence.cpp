#include "ilc/design/convergence.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <sstream>

#include "ilc/core/errors.h"

namespace ilc::design {
namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

using ::ilc::internal::Fail;

void CheckOperator(const LinearOperator& t, const char* where) {
  ILC_CHECK_ARGUMENT(t.rows > 0 && t.cols > 0, where, ": the operator is ", t.rows, "x", t.cols,
                     ", expected a non-empty size");
  ILC_CHECK_ARGUMENT(static_cast<bool>(t.apply) && static_cast<bool>(t.apply_transpose), where,
                     ": the operator needs both apply and apply_transpose");
}

Eigen::VectorXd RandomUnitVector(Eigen::Index n, std::uint64_t seed) {
  std::mt19937_64 generator(seed);
  std::normal_distribution<double> normal;
  Eigen::VectorXd v(n);
  for (Eigen::Index i = 0; i < n; ++i) v(i) = normal(generator);
  return v / v.norm();
}

// y = T^T T x, with a scratch vector for T x.
struct NormalOperator {
  const LinearOperator& t;
  Eigen::VectorXd scratch;
  int products = 0;
  void operator()(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y) {
    t.apply(x, &scratch);
    t.apply_transpose(scratch, y);
    ++products;
  }
};

void Power(const LinearOperator& t, const SpectralNormOptions& options, SpectralNormSummary* s) {
  NormalOperator m{t, {}, 0};
  Eigen::VectorXd x = RandomUnitVector(t.cols, options.seed), y;
  double lambda_prev = -1.0;
  while (m.products < options.max_products) {
    m(x, &y);
    const double lambda = x.dot(y);
    const double norm = y.norm();
    if (!(norm > 0.0)) {
      s->termination = SpectralNormSummary::Termination::kZeroOperator;
      s->sigma_max = 0.0;
      s->relative_accuracy = 0.0;
      s->right_vector = x;
      s->products = m.products;
      return;
    }
    const double residual = (y - lambda * x).norm();
    s->sigma_max = std::sqrt(std::max(lambda, 0.0));
    s->right_vector = x;
    s->relative_accuracy = 0.5 * residual * residual / std::max(lambda * lambda, 1e-300);
    if (lambda_prev >= 0.0 && std::abs(lambda - lambda_prev) <= options.tolerance * lambda &&
        residual <= std::sqrt(options.tolerance) * lambda) {
      s->termination = SpectralNormSummary::Termination::kConverged;
      s->products = m.products;
      return;
    }
    lambda_prev = lambda;
    x = y / norm;
  }
  s->products = m.products;
  s->termination = SpectralNormSummary::Termination::kMaxProducts;
  s->message = internal::Concat("no convergence in ", options.max_products, " products");
}

void Lanczos(const LinearOperator& t, const SpectralNormOptions& options, SpectralNormSummary* s) {
  const Eigen::Index n = t.cols;
  const Eigen::Index kmax = std::min<Eigen::Index>(options.krylov_dimension, n);
  NormalOperator m{t, {}, 0};
  Eigen::MatrixXd v(n, kmax);
  Eigen::VectorXd alpha(kmax), beta(kmax), w, start = RandomUnitVector(n, options.seed);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ritz;
  while (true) {
    v.col(0) = start;
    for (Eigen::Index j = 0; j < kmax; ++j) {
      m(v.col(j), &w);
      alpha(j) = v.col(j).dot(w);
      // Full reorthogonalisation (twice is enough, Kahan-Parlett).
      for (int pass = 0; pass < 2; ++pass) {
        w.noalias() -= v.leftCols(j + 1) * (v.leftCols(j + 1).transpose() * w);
      }
      beta(j) = w.norm();
      ritz.computeFromTridiagonal(alpha.head(j + 1), beta.head(j), Eigen::ComputeEigenvectors);
      const double theta = ritz.eigenvalues()(j);
      const Eigen::VectorXd y = ritz.eigenvectors().col(j);
      const double residual = beta(j) * std::abs(y(j));
      if (j == 0 && !(theta > 0.0) && beta(0) == 0.0) {
        s->termination = SpectralNormSummary::Termination::kZeroOperator;
        s->sigma_max = 0.0;
        s->relative_accuracy = 0.0;
        s->right_vector = start;
        s->products = m.products;
        return;
      }
      s->sigma_max = std::sqrt(std::max(theta, 0.0));
      s->relative_accuracy = 0.5 * residual / std::max(theta, 1e-300);
      const bool invariant = beta(j) <= 1e-15 * std::max(theta, 1e-300);
      if (residual <= options.tolerance * theta || invariant) {
        s->right_vector = v.leftCols(j + 1) * y;
        s->right_vector.normalize();
        s->termination = SpectralNormSummary::Termination::kConverged;
        s->products = m.products;
        return;
      }
      if (m.products >= options.max_products) {
        s->right_vector = v.leftCols(j + 1) * y;
        s->right_vector.normalize();
        s->termination = SpectralNormSummary::Termination::kMaxProducts;
        s->message = internal::Concat("no convergence in ", options.max_products,
                                      " products, residual ", residual / theta);
        s->products = m.products;
        return;
      }
      if (j + 1 < kmax) {
        v.col(j + 1) = w / beta(j);
      } else {
        start = v * y;  // restart from the best Ritz vector
        start.normalize();
      }
    }
  }
}

}  // namespace

// --- LinearOperator -----------------------------------------------------------

LinearOperator LinearOperator::FromMatrix(const Eigen::Ref<const Eigen::MatrixXd>& a) {
  auto m = std::make_shared<const Eigen::MatrixXd>(a);
  LinearOperator op;
  op.rows = a.rows();
  op.cols = a.cols();
  op.apply = [m](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y) {
    y->noalias() = *m * x;
  };
  op.apply_transpose = [m](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y) {
    y->noalias() = m->transpose() * x;
  };
  return op;
}

LinearOperator LinearOperator::FromSparse(const Eigen::SparseMatrix<double>& a) {
  auto m = std::make_shared<const Eigen::SparseMatrix<double>>(a);
  LinearOperator op;
  op.rows = a.rows();
  op.cols = a.cols();
  op.apply = [m](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y) { *y = *m * x; };
  op.apply_transpose = [m](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y) {
    *y = m->transpose() * x;
  };
  return op;
}

LinearOperator LinearOperator::FromLifted(const LiftedSystem& system) {
  auto g = std::make_shared<const LiftedSystem>(system);
  LinearOperator op;
  op.rows = system.samples() * system.outputs();
  op.cols = system.samples() * system.inputs();
  op.apply = [g](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y) {
    g->Apply(x, y);
  };
  op.apply_transpose = [g](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y) {
    g->ApplyTranspose(x, y);
  };
  return op;
}

LinearOperator LinearOperator::Identity(Eigen::Index n) {
  LinearOperator op;
  op.rows = n;
  op.cols = n;
  op.apply = [](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y) { *y = x; };
  op.apply_transpose = op.apply;
  return op;
}

Eigen::MatrixXd LinearOperator::ToDense() const {
  CheckOperator(*this, "LinearOperator::ToDense");
  Eigen::MatrixXd a(rows, cols);
  Eigen::VectorXd e = Eigen::VectorXd::Zero(cols), y;
  for (Eigen::Index i = 0; i < cols; ++i) {
    e(i) = 1.0;
    apply(e, &y);
    a.col(i) = y;
    e(i) = 0.0;
  }
  return a;
}

LinearOperator Transpose(const LinearOperator& a) {
  CheckOperator(a, "Transpose");
  LinearOperator op;
  op.rows = a.cols;
  op.cols = a.rows;
  op.apply = a.apply_transpose;
  op.apply_transpose = a.apply;
  return op;
}

LinearOperator Scale(double alpha, const LinearOperator& a) {
  CheckOperator(a, "Scale");
  LinearOperator op;
  op.rows = a.rows;
  op.cols = a.cols;
  op.apply = [=](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y) {
    a.apply(x, y);
    *y *= alpha;
  };
  op.apply_transpose = [=](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y) {
    a.apply_transpose(x, y);
    *y *= alpha;
  };
  return op;
}

LinearOperator Compose(const LinearOperator& a, const LinearOperator& b) {
  CheckOperator(a, "Compose");
  CheckOperator(b, "Compose");
  ILC_CHECK_ARGUMENT(a.cols == b.rows, "Compose: a is ", a.rows, "x", a.cols, ", b is ", b.rows,
                     "x", b.cols, "; a.cols must equal b.rows");
  LinearOperator op;
  op.rows = a.rows;
  op.cols = b.cols;
  auto tmp = std::make_shared<Eigen::VectorXd>();
  op.apply = [a, b, tmp](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y) {
    b.apply(x, tmp.get());
    a.apply(*tmp, y);
  };
  op.apply_transpose = [a, b, tmp](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y) {
    a.apply_transpose(x, tmp.get());
    b.apply_transpose(*tmp, y);
  };
  return op;
}

LinearOperator Combine(double alpha, const LinearOperator& a, double beta,
                       const LinearOperator& b) {
  CheckOperator(a, "Combine");
  CheckOperator(b, "Combine");
  ILC_CHECK_ARGUMENT(a.rows == b.rows && a.cols == b.cols, "Combine: a is ", a.rows, "x", a.cols,
                     ", b is ", b.rows, "x", b.cols, "; expected equal sizes");
  LinearOperator op;
  op.rows = a.rows;
  op.cols = a.cols;
  auto tmp = std::make_shared<Eigen::VectorXd>();
  op.apply = [=](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y) {
    a.apply(x, y);
    b.apply(x, tmp.get());
    *y = alpha * *y + beta * *tmp;
  };
  op.apply_transpose = [=](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y) {
    a.apply_transpose(x, y);
    b.apply_transpose(x, tmp.get());
    *y = alpha * *y + beta * *tmp;
  };
  return op;
}

LinearOperator IterationOperator(const LinearOperator& q, const LinearOperator& l,
                                 const LinearOperator& g) {
  const LinearOperator lg = Compose(l, g);
  ILC_CHECK_ARGUMENT(lg.rows == lg.cols, "IterationOperator: L G is ", lg.rows, "x", lg.cols,
                     ", expected square (L: inputs x outputs, G: outputs x inputs)");
  const LinearOperator t = Combine(1.0, LinearOperator::Identity(lg.rows), -1.0, lg);
  if (q.rows == 0) return t;
  return Compose(q, t);
}

LinearOperator RestrictToFreeInputs(const LinearOperator& t, Eigen::Index tail) {
  CheckOperator(t, "RestrictToFreeInputs");
  ILC_CHECK_ARGUMENT(t.rows == t.cols, "RestrictToFreeInputs: T is ", t.rows, "x", t.cols,
                     ", expected square");
  ILC_CHECK_ARGUMENT(tail >= 0 && tail < t.rows, "RestrictToFreeInputs: tail = ", tail,
                     " must be in [0, ", t.rows, ")");
  if (tail == 0) return t;
  const Eigen::Index n = t.rows, free = n - tail;
  auto padded = std::make_shared<Eigen::VectorXd>(Eigen::VectorXd::Zero(n));
  auto out = std::make_shared<Eigen::VectorXd>();
  LinearOperator op;
  op.rows = free;
  op.cols = free;
  op.apply = [=](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y) {
    padded->head(free) = x;
    padded->tail(tail).setZero();
    t.apply(*padded, out.get());
    *y = out->head(free);
  };
  op.apply_transpose = [=](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y) {
    padded->head(free) = x;
    padded->tail(tail).setZero();
    t.apply_transpose(*padded, out.get());
    *y = out->head(free);
  };
  return op;
}

// --- Spectral norm -----------------------------------------------------------------

bool SpectralNormOptions::IsValid(std::string* why) const {
  if (max_products < 1) {
    return Fail(why, internal::Concat("max_products = ", max_products, " must be >= 1"));
  }
  if (!(tolerance > 0.0 && tolerance < 0.1)) {
    return Fail(why, internal::Concat("tolerance = ", tolerance, " must be in (0, 0.1)"));
  }
  if (krylov_dimension < 2) {
    return Fail(why, internal::Concat("krylov_dimension = ", krylov_dimension, " must be >= 2"));
  }
  return true;
}

const char* ToString(SpectralNormSummary::Termination termination) {
  switch (termination) {
    case SpectralNormSummary::Termination::kNotRun:
      return "not run";
    case SpectralNormSummary::Termination::kConverged:
      return "converged";
    case SpectralNormSummary::Termination::kMaxProducts:
      return "max products";
    case SpectralNormSummary::Termination::kZeroOperator:
      return "zero operator";
  }
  return "?";
}

std::string SpectralNormSummary::BriefReport() const {
  std::ostringstream os;
  os << "sigma_max " << sigma_max << " (" << ToString(termination) << ", " << products
     << " products, relative accuracy " << relative_accuracy << ")";
  if (!message.empty()) os << ": " << message;
  return os.str();
}

SpectralNormSummary SpectralNorm(const LinearOperator& t, const SpectralNormOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "SpectralNorm: invalid options: ", why);
  CheckOperator(t, "SpectralNorm");
  const double start = Now();
  SpectralNormSummary summary;
  if (options.method == SpectralNormMethod::kPower) {
    Power(t, options, &summary);
  } else {
    Lanczos(t, options, &summary);
  }
  summary.time_s = Now() - start;
  return summary;
}

bool LiftedConvergenceReport::MonotonicallyConvergent() const {
  if (estimates.empty() || !(worst < 1.0)) return false;
  return std::all_of(estimates.begin(), estimates.end(),
                     [](const SpectralNormSummary& s) { return s.IsConverged(); });
}

LiftedConvergenceReport LiftedConvergence(const LinearOperator& q, const LinearOperator& l,
                                          const std::vector<LinearOperator>& plants,
                                          Eigen::Index frozen_tail,
                                          const SpectralNormOptions& options) {
  ILC_CHECK_ARGUMENT(!plants.empty(), "LiftedConvergence: no plant given");
  LiftedConvergenceReport report;
  for (std::size_t i = 0; i < plants.size(); ++i) {
    const LinearOperator t = RestrictToFreeInputs(IterationOperator(q, l, plants[i]), frozen_tail);
    report.estimates.push_back(SpectralNorm(t, options));
    if (i == 0 || report.estimates.back().sigma_max > report.worst) {
      report.worst = report.estimates.back().sigma_max;
      report.worst_index = i;
    }
  }
  return report;
}

// --- Frequency domain --------------------------------------------------------------

namespace {
FrequencyConvergenceReport Summarise(const Eigen::Ref<const Eigen::VectorXd>& f,
                                     Eigen::MatrixXd factor) {
  FrequencyConvergenceReport report;
  report.frequencies_hz = f;
  report.factor = std::move(factor);
  report.max_factor = report.factor.rowwise().maxCoeff();
  Eigen::Index i = 0, k = 0;
  report.worst = report.factor.maxCoeff(&i, &k);
  report.worst_index = static_cast<std::size_t>(i);
  report.worst_at_hz = f(k);
  return report;
}
}  // namespace

FrequencyConvergenceReport FrequencyConvergence(
    const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz,
    const Eigen::Ref<const Eigen::VectorXcd>& q, const Eigen::Ref<const Eigen::VectorXcd>& l,
    const std::vector<Eigen::VectorXcd>& plants) {
  const Eigen::Index nf = frequencies_hz.size();
  ILC_CHECK_ARGUMENT(nf > 0, "FrequencyConvergence: no frequency given");
  ILC_CHECK_ARGUMENT(!plants.empty(), "FrequencyConvergence: no plant given");
  ILC_CHECK_ARGUMENT(q.size() == 0 || q.size() == nf, "FrequencyConvergence: q has ", q.size(),
                     " entries, expected ", nf, " (one per frequency) or none (Q = 1)");
  ILC_CHECK_ARGUMENT(l.size() == nf, "FrequencyConvergence: l has ", l.size(),
                     " entries, expected ", nf);
  Eigen::MatrixXd factor(static_cast<Eigen::Index>(plants.size()), nf);
  for (std::size_t i = 0; i < plants.size(); ++i) {
    ILC_CHECK_ARGUMENT(plants[i].size() == nf, "FrequencyConvergence: plant ", i, " has ",
                       plants[i].size(), " entries, expected ", nf);
    for (Eigen::Index k = 0; k < nf; ++k) {
      const double qk = q.size() == 0 ? 1.0 : std::abs(q(k));
      factor(static_cast<Eigen::Index>(i), k) = qk * std::abs(1.0 - l(k) * plants[i](k));
    }
  }
  return Summarise(frequencies_hz, std::move(factor));
}

FrequencyConvergenceReport FrequencyConvergence(
    const SerialIlcChannel& channel, const std::vector<StateSpace>& plants,
    const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz) {
  ILC_CHECK_ARGUMENT(!plants.empty(), "FrequencyConvergence: no plant given");
  Eigen::MatrixXd factor(static_cast<Eigen::Index>(plants.size()), frequencies_hz.size());
  for (std::size_t i = 0; i < plants.size(); ++i) {
    factor.row(static_cast<Eigen::Index>(i)) =
        ConvergenceFactor(channel, plants[i], frequencies_hz).factor.transpose();
  }
  return Summarise(frequencies_hz, std::move(factor));
}

// --- Sampling ----------------------------------------------------------------------

bool ModelSamplingOptions::IsValid(std::string* why) const {
  if (count < 1) return Fail(why, internal::Concat("count = ", count, " must be >= 1"));
  if (!(scale > 0.0) || !std::isfinite(scale)) {
    return Fail(why, internal::Concat("scale = ", scale, " must be finite and > 0"));
  }
  return true;
}

std::vector<StateSpace> SampleModels(
    const Eigen::Ref<const Eigen::VectorXd>& mean,
    const Eigen::Ref<const Eigen::MatrixXd>& covariance,
    const std::function<StateSpace(const Eigen::VectorXd&)>& model_of,
    const ModelSamplingOptions& options, std::vector<Eigen::VectorXd>* parameters) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "SampleModels: invalid options: ", why);
  const Eigen::Index n = mean.size();
  ILC_CHECK_ARGUMENT(covariance.rows() == n && covariance.cols() == n,
                     "SampleModels: covariance is ", covariance.rows(), "x", covariance.cols(),
                     ", expected ", n, "x", n, " (the size of mean)");
  ILC_CHECK_ARGUMENT(mean.allFinite() && covariance.allFinite(),
                     "SampleModels: mean and covariance must be finite");
  ILC_CHECK_ARGUMENT(static_cast<bool>(model_of), "SampleModels: model_of is empty");
  const double size = std::max(covariance.cwiseAbs().maxCoeff(), 1e-300);
  ILC_CHECK_ARGUMENT((covariance - covariance.transpose()).cwiseAbs().maxCoeff() <= 1e-10 * size,
                     "SampleModels: the covariance is not symmetric");
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(covariance);
  ILC_CHECK_ARGUMENT(eig.eigenvalues().minCoeff() >= -1e-10 * size,
                     "SampleModels: the covariance has a negative eigenvalue ",
                     eig.eigenvalues().minCoeff());
  const Eigen::MatrixXd factor =
      eig.eigenvectors() *
      (options.scale * eig.eigenvalues().cwiseMax(0.0)).cwiseSqrt().asDiagonal();
  std::mt19937_64 generator(options.seed);
  std::normal_distribution<double> normal;
  std::vector<StateSpace> models;
  models.reserve(static_cast<std::size_t>(options.count));
  if (parameters != nullptr) parameters->clear();
  Eigen::VectorXd z(n);
  for (int i = 0; i < options.count; ++i) {
    for (Eigen::Index k = 0; k < n; ++k) z(k) = normal(generator);
    const Eigen::VectorXd theta = mean + factor * z;
    models.push_back(model_of(theta));
    if (parameters != nullptr) parameters->push_back(theta);
  }
  return models;
}

}  // namespace ilc::design
