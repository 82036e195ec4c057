#pragma once
// Lifted (supervector) form of discrete MIMO systems over a finite trial.
//
// A trial of N samples of a discrete system with m inputs and p outputs,
//
//   x[k+1] = A_k x[k] + B_k u[k - d],   y[k] = C_k x[k] + D_k u[k - d],   x[0] = 0,
//
// (u[k - d] = 0 for k < d, d = input delay in samples) is the linear map
// y = G u between the supervectors u = [u[0]; ...; u[N-1]] (N m entries) and
// y = [y[0]; ...; y[N-1]] (N p entries), sample-major. G is block lower
// triangular with p x m blocks (Bristow, Tharayil, Alleyne, "A survey of
// iterative learning control", IEEE CSM 2006, eq. (4)):
//
//   G_{k,i} = H(k, i + d),   H(k, k) = D_k,   H(k, l) = C_k A_{k-1} ... A_{l+1} B_l  (k > l),
//
// and zero where k < i + d. For an LTI model H(k, l) = h_{k-l} are the Markov
// parameters h_0 = D, h_j = C A^{j-1} B.
//
// The relative degree r is the smallest lag with a non-zero Markov
// parameter; together with the delay the first s = r + d outputs of a
// trial cannot be changed by u and the last s inputs change no output of
// the trial. LiftedSystem never stores G: Apply / ApplyTranspose cost
// O(N n^2) by simulation, and Dense() builds G explicitly only when asked
// (small N, e.g. as a test reference).

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "ilc/core/lti.h"

namespace ilc::design {

/// A discrete linear time-varying model along a trial of N samples, e.g. a
/// model linearised along the arm's extension. Element k of each vector is
/// the model at sample k; all four have N elements (A[N-1], B[N-1] are
/// not used but must be given). Sizes: A[k] n x n, B[k] n x m, C[k] p x n,
/// D[k] p x m, the same for every k.
struct LtvSystem {
  std::vector<Eigen::MatrixXd> A, B, C, D;
  double sample_time = 0.0;  ///< s, > 0

  Eigen::Index samples() const { return static_cast<Eigen::Index>(A.size()); }
  Eigen::Index states() const { return A.empty() ? 0 : A.front().rows(); }
  Eigen::Index inputs() const { return B.empty() ? 0 : B.front().cols(); }
  Eigen::Index outputs() const { return C.empty() ? 0 : C.front().rows(); }
};

/// How a model is lifted.
struct LiftedSystemOptions {
  /// Input delay d in samples (>= 0): the input acts on the model d samples
  /// after it is applied, as in x[k+1] = A x[k] + B u[k - d].
  Eigen::Index input_delay = 0;

  /// Relative degree r used to shift the error horizon. -1 detects it as
  /// the smallest lag j with a Markov parameter larger than zero_tolerance
  /// (relative, see below). A value given here must lie in [0, detected].
  int relative_degree = -1;

  /// A Markov parameter H(k+j, k) counts as zero if its largest entry is at
  /// most zero_tolerance * |C| |A|^(j-1) |B| (j > 0) or
  /// zero_tolerance * (|D| + |C| |B|) (j = 0), Frobenius norms. In (0, 1).
  double zero_tolerance = 1e-10;

  bool IsValid(std::string* why) const;
};

/// The supervector form of a discrete LTI or LTV model over N samples.
/// Immutable after construction; copies share the model matrices (one set
/// for LTI models, N for LTV ones), so copying is O(1).
///
/// Storage: the model at sample k lies in two contiguous column-major
/// blocks, [A_k B_k] (n x (n + m)) and [C_k D_k] (p x (n + m)), and the
/// blocks of consecutive samples follow each other in one array each, so
/// that a sweep along the trial reads two streams (what the Riccati and
/// interior-point backends do per stage).
class LiftedSystem {
 public:
  using MatrixMap = Eigen::Map<const Eigen::MatrixXd>;

  /// LTI model (must be discrete) over `samples` samples.
  /// @throws std::invalid_argument if the model is continuous, sizes do not
  ///         match, samples < 1, the options are invalid, or the output does
  ///         not depend on the input within the trial.
  LiftedSystem(const StateSpace& model, Eigen::Index samples,
               const LiftedSystemOptions& options = {});

  /// LTV model; N = model.samples().
  /// @throws std::invalid_argument as above, or if the N models differ in size.
  explicit LiftedSystem(LtvSystem model, const LiftedSystemOptions& options = {});

  Eigen::Index samples() const { return samples_; }          ///< N
  Eigen::Index states() const { return n_; }                 ///< n
  Eigen::Index inputs() const { return m_; }                 ///< m
  Eigen::Index outputs() const { return p_; }                ///< p
  Eigen::Index input_delay() const { return input_delay_; }  ///< d
  int relative_degree() const { return relative_degree_; }   ///< r
  /// s = r + d: outputs y[0..s-1] and inputs u[N-s..N-1] are decoupled.
  Eigen::Index shift() const { return input_delay_ + relative_degree_; }
  bool IsTimeInvariant() const { return slots_ == 1; }
  double sample_time() const { return sample_time_; }

  /// The model at sample k (0 <= k < N; the same matrices for an LTI
  /// model), as views of the shared storage (valid while a copy of this
  /// system lives). A(k) n x n, B(k) n x m, C(k) p x n, D(k) p x m.
  MatrixMap A(Eigen::Index k) const { return MatrixMap(AB(k), n_, n_); }
  MatrixMap B(Eigen::Index k) const { return MatrixMap(AB(k) + n_ * n_, n_, m_); }
  MatrixMap C(Eigen::Index k) const { return MatrixMap(CD(k), p_, n_); }
  MatrixMap D(Eigen::Index k) const { return MatrixMap(CD(k) + p_ * n_, p_, m_); }

  /// y = G u by simulation, O(N n^2). u: N m, y: resized to N p.
  /// @throws std::invalid_argument on a wrong size of u.
  void Apply(const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::VectorXd* y) const;

  /// u = G^T y by the adjoint (backward) simulation, O(N n^2). y: N p,
  /// u: resized to N m.
  /// @throws std::invalid_argument on a wrong size of y.
  void ApplyTranspose(const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd* u) const;

  /// The p x m block G_{k,i} (zero above the delayed diagonal), O((k-i) n^2 m).
  Eigen::MatrixXd Block(Eigen::Index k, Eigen::Index i) const;

  /// The dense N p x N m matrix G, O(N^2 n^2 m) time and N^2 p m memory.
  /// Meant for small N (test references, small designs).
  /// @throws std::invalid_argument if N p * N m > max_entries.
  Eigen::MatrixXd Dense(Eigen::Index max_entries = 25'000'000) const;

 private:
  Eigen::Index Slot(Eigen::Index k) const { return slots_ == 1 ? 0 : k; }
  const double* AB(Eigen::Index k) const { return ab_ + Slot(k) * n_ * (n_ + m_); }
  const double* CD(Eigen::Index k) const { return cd_ + Slot(k) * p_ * (n_ + m_); }
  struct Storage;  // the arrays behind ab_ and cd_ (lifted.cpp)
  /// Allocates the storage of `slots` models (n states, m inputs, p
  /// outputs) for the constructor to fill.
  Storage& Store(Eigen::Index slots, Eigen::Index n, Eigen::Index m, Eigen::Index p);
  void Initialise(const LiftedSystemOptions& options);

  std::shared_ptr<const Storage> model_;  // shared by copies (immutable)
  const double* ab_ = nullptr;  // n x slots (n + m): [A_k B_k] of slot k at columns k (n + m)
  const double* cd_ = nullptr;  // p x slots (n + m): [C_k D_k]
  Eigen::Index slots_ = 0;      // 1 (LTI) or N
  Eigen::Index n_ = 0, m_ = 0, p_ = 0;
  Eigen::Index samples_ = 0;
  Eigen::Index input_delay_ = 0;
  int relative_degree_ = 0;
  double sample_time_ = 0.0;
};

}  // namespace ilc::design
