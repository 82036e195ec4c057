#pragma once
// Convergence checks of linear learning laws, in the lifted (trial) domain
// and in the frequency domain, for one model or a set of models (e.g.
// models sampled from an identification covariance).
//
// A linear law u_{j+1} = Q (u_j + L e_j) on a plant with lifted map G and
// e_j = r - G u_j (lifted.h) iterates u_{j+1} = T u_j + const with
//
//   T = Q (I - L G)                                         (Bristow et al. 2006, eq. 13).
//
// Monotone convergence in the 2-norm holds if sigma_max(T) < 1 (and
// asymptotic convergence iff the spectral radius of T is < 1). For long
// trials and LTI Q, L, P the lifted operators are Toeplitz and
// sigma_max(T) tends to the frequency-domain factor
//
//   max_f |Q(f)| |1 - L(f) P(f)|     (f in [0, Nyquist], Bristow et al. eq. 16),
//
// so |Q (1 - L P)| < 1 is the frequency-domain criterion. Both are here:
// SpectralNorm estimates sigma_max of a matrix-free operator (apply and
// adjoint, e.g. by simulation, O(N n^2) per product) by power iteration or
// Lanczos on T^T T, and FrequencyConvergence evaluates the factor over a
// set of plants.
//
// Frozen inputs: the last s = r + d inputs of a trial change no output of
// it (lifted.h), so a law that leaves them alone has T v = v on them and
// sigma_max(T) = 1 however good the law. LiftedIterationOptions::frozen_tail
// restricts T to the other inputs, which decide the error.

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "ilc/core/lti.h"
#include "ilc/design/lifted.h"
#include "ilc/design/serial_ilc.h"

namespace ilc::design {

/// A linear map from R^cols to R^rows given by its product and the product
/// with its transpose. Both functions resize their output.
struct LinearOperator {
  using Product =
      std::function<void(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* y)>;
  Eigen::Index rows = 0;
  Eigen::Index cols = 0;
  Product apply;            ///< y = A x, x: cols, y: rows
  Product apply_transpose;  ///< y = A^T x, x: rows, y: cols

  /// A dense matrix (copied).
  static LinearOperator FromMatrix(const Eigen::Ref<const Eigen::MatrixXd>& a);
  /// A sparse matrix (copied).
  static LinearOperator FromSparse(const Eigen::SparseMatrix<double>& a);
  /// G of a lifted system (copied; cheap for LTI models): Apply / ApplyTranspose.
  static LinearOperator FromLifted(const LiftedSystem& system);
  /// The n x n identity.
  static LinearOperator Identity(Eigen::Index n);
  /// The dense matrix of the operator, column by column (cols products):
  /// for tests and small sizes.
  Eigen::MatrixXd ToDense() const;
};

/// A^T (apply and apply_transpose swapped).
LinearOperator Transpose(const LinearOperator& a);
/// alpha A.
LinearOperator Scale(double alpha, const LinearOperator& a);
/// a * b (a.cols == b.rows). @throws std::invalid_argument on mismatched sizes.
LinearOperator Compose(const LinearOperator& a, const LinearOperator& b);
/// alpha a + beta b (same sizes). @throws std::invalid_argument on mismatched sizes.
LinearOperator Combine(double alpha, const LinearOperator& a, double beta, const LinearOperator& b);

enum class SpectralNormMethod {
  /// Power iteration on T^T T: x <- T^T T x / |T^T T x|, estimate
  /// sqrt(x^T T^T T x). Converges like (sigma_2 / sigma_1)^(2k).
  kPower,
  /// Lanczos on T^T T with full reorthogonalisation, restarted from the
  /// Ritz vector: the same products, far fewer of them when the top
  /// singular values cluster (as for Toeplitz operators).
  kLanczos,
};

struct SpectralNormOptions {
  SpectralNormMethod method = SpectralNormMethod::kLanczos;
  /// Largest number of products with T^T T, >= 1.
  int max_products = 2000;
  /// Stop when the estimate of lambda = sigma^2 is certain to this relative
  /// accuracy: kLanczos: the Ritz residual |beta_k s_k| <= tolerance lambda;
  /// kPower: the relative change of lambda in one step <= tolerance and the
  /// residual |T^T T x - lambda x| <= sqrt(tolerance) lambda. In (0, 0.1).
  double tolerance = 1e-12;
  /// kLanczos: Krylov dimension before a restart, >= 2.
  int krylov_dimension = 60;
  /// Seed of the random start vector.
  std::uint64_t seed = 1;
  bool IsValid(std::string* why) const;
};

struct SpectralNormSummary {
  enum class Termination { kNotRun, kConverged, kMaxProducts, kZeroOperator };
  Termination termination = Termination::kNotRun;
  std::string message;
  double sigma_max = std::numeric_limits<double>::quiet_NaN();  ///< the estimate
  /// Relative accuracy bound of sigma_max reached (half that of lambda).
  double relative_accuracy = std::numeric_limits<double>::quiet_NaN();
  int products = 0;              ///< products with T^T T (2 operator applications each)
  Eigen::VectorXd right_vector;  ///< unit v with |T v| ~ sigma_max
  double time_s = 0.0;
  bool IsConverged() const {
    return termination == Termination::kConverged || termination == Termination::kZeroOperator;
  }
  std::string BriefReport() const;
};
const char* ToString(SpectralNormSummary::Termination termination);

/// sigma_max(T) = the largest singular value of T, matrix-free.
/// @throws std::invalid_argument if the options are invalid or T has no
///         apply/apply_transpose or zero size.
SpectralNormSummary SpectralNorm(const LinearOperator& t, const SpectralNormOptions& options = {});

/// The iteration operator T = Q (I - L G) of a law on a plant. Q may be
/// empty (rows == 0: Q = I). Sizes: G is (N p) x (N m), L (N m) x (N p),
/// Q (N m) x (N m).
/// @throws std::invalid_argument on mismatched sizes.
LinearOperator IterationOperator(const LinearOperator& q, const LinearOperator& l,
                                 const LinearOperator& g);

/// T restricted to its first t.cols - tail inputs and t.rows - tail outputs
/// (S T S^T with S the selection), see "Frozen inputs" above.
/// @throws std::invalid_argument unless T is square and 0 <= tail < t.rows.
LinearOperator RestrictToFreeInputs(const LinearOperator& t, Eigen::Index tail);

/// sigma_max(T_i) of a law on each of a set of plants.
struct LiftedConvergenceReport {
  std::vector<SpectralNormSummary> estimates;  ///< one per plant
  double worst = 0.0;                          ///< max_i sigma_max(T_i)
  std::size_t worst_index = 0;
  /// worst < 1 and every estimate converged.
  bool MonotonicallyConvergent() const;
};

/// sigma_max(restricted Q (I - L G_i)) for each plant G_i.
/// @throws std::invalid_argument as IterationOperator / SpectralNorm.
LiftedConvergenceReport LiftedConvergence(const LinearOperator& q, const LinearOperator& l,
                                          const std::vector<LinearOperator>& plants,
                                          Eigen::Index frozen_tail,
                                          const SpectralNormOptions& options = {});

/// |Q(f)| |1 - L(f) P_i(f)| on each of a set of SISO plants.
struct FrequencyConvergenceReport {
  Eigen::VectorXd frequencies_hz;
  Eigen::MatrixXd factor;       ///< plants x frequencies
  Eigen::VectorXd max_factor;   ///< per plant
  double worst = 0.0;           ///< max over plants and frequencies
  std::size_t worst_index = 0;  ///< plant of the worst factor
  double worst_at_hz = 0.0;
  bool Converges() const { return worst < 1.0; }
};

/// From frequency responses: q and l (one entry per frequency; q empty
/// means Q = 1) and one vector per plant. Any complex values (e.g. from
/// measured FRFs).
/// @throws std::invalid_argument on mismatched sizes or no plant.
FrequencyConvergenceReport FrequencyConvergence(
    const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz,
    const Eigen::Ref<const Eigen::VectorXcd>& q, const Eigen::Ref<const Eigen::VectorXcd>& l,
    const std::vector<Eigen::VectorXcd>& plants);

/// For a serial ILC channel (its Q, gain g and L; serial_ilc.h) on each
/// discrete SISO plant: ConvergenceFactor(channel, P_i, f).
/// @throws std::invalid_argument as ConvergenceFactor, or if plants is empty.
FrequencyConvergenceReport FrequencyConvergence(
    const SerialIlcChannel& channel, const std::vector<StateSpace>& plants,
    const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz);

/// Models sampled from a Gaussian parameter distribution.
struct ModelSamplingOptions {
  int count = 100;         ///< samples, >= 1
  std::uint64_t seed = 1;  ///< of the std::mt19937_64 generator
  /// Draw theta = mean + sqrt(scale) L z (z standard normal, L L^T = covariance
  /// by an eigendecomposition, so a singular covariance is fine); scale > 0
  /// widens (> 1) or narrows the distribution, e.g. 9 for 3-sigma models.
  double scale = 1.0;
  bool IsValid(std::string* why) const;
};

/// Draws `count` parameter vectors from N(mean, scale * covariance) (e.g. an
/// identification result and its covariance) and maps each to a model with
/// `model_of`. If `parameters` is not null it receives the drawn vectors.
/// @throws std::invalid_argument if covariance is not square of mean's size,
///         not symmetric (1e-10 relative) or has a negative eigenvalue
///         below -1e-10 |covariance|, or the options are invalid.
std::vector<StateSpace> SampleModels(
    const Eigen::Ref<const Eigen::VectorXd>& mean,
    const Eigen::Ref<const Eigen::MatrixXd>& covariance,
    const std::function<StateSpace(const Eigen::VectorXd&)>& model_of,
    const ModelSamplingOptions& options = {}, std::vector<Eigen::VectorXd>* parameters = nullptr);

}  // namespace ilc::design
