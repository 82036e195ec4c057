#pragma once
// Private to ilc::design: the norm-optimal problem as the backends see it,
// the backend interface, and the sparse (states as variables) QP layout
// shared by the CHOLMOD and Ipopt backends.

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>
#include <vector>

#include "ilc/design/lifted.h"
#include "ilc/design/norm_optimal.h"

namespace ilc::design::internal {

/// The problem after Setup's checks. Model time k runs over [d, N); the
/// free input du_i (i in [0, Nf), Nf = N - s) acts at model time k = i + d;
/// outputs k in [s, N) are weighted.
struct NormOptimalProblem {
  explicit NormOptimalProblem(const LiftedSystem& lifted) : system(lifted) {}

  LiftedSystem system;
  Weight Q;   ///< p x p, not zero
  Weight SR;  ///< S + R, m x m (zero weight if both are zero)
  Weight R;   ///< m x m, may be zero
  NormOptimalConstraints constraints;

  Eigen::Index N = 0, n = 0, m = 0, p = 0, d = 0, r = 0, s = 0, free_inputs = 0;

  bool HasInput(Eigen::Index k) const { return k >= d && k < N - r; }
  bool HasOutput(Eigen::Index k) const { return k >= s; }
  /// True if the weights do not change along the trial.
  bool ConstantWeights() const { return Q.IsConstant() && SR.IsConstant() && R.IsConstant(); }
};

class Backend {
 public:
  virtual ~Backend() = default;
  /// Factors once. @throws std::invalid_argument if the problem is singular.
  virtual void Setup(const NormOptimalProblem& problem, NormOptimalSetupSummary* summary) = 0;
  /// du (resized to Nf m) for trial data u (N m), e (N p), y (N p or empty).
  /// Fills termination, message, iterations and the backend's residuals.
  virtual void Solve(const Eigen::Ref<const Eigen::VectorXd>& u,
                     const Eigen::Ref<const Eigen::VectorXd>& e,
                     const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd* du,
                     NormOptimalSummary* summary) = 0;
  virtual void ResetWarmStart() {}
};

std::unique_ptr<Backend> MakeRiccatiBackend(const NormOptimalOptions& options);
std::unique_ptr<Backend> MakeCholmodBackend(const NormOptimalOptions& options);
std::unique_ptr<Backend> MakeDenseBackend(const NormOptimalOptions& options);
std::unique_ptr<Backend> MakeIpoptBackend(const NormOptimalOptions& options);
std::unique_ptr<Backend> MakeInteriorPointBackend(const NormOptimalOptions& options);

/// Variables z of the sparse QP, in time order: for k = d .. N-1 the input
/// v_k = du_{k-d} (m, if HasInput(k)), the output change y_k (p, if
/// HasOutput(k)), then the state change x_{k+1} (n, if k + 1 < N).
/// Constraints E z = 0: for k = d .. N-2 the dynamics rows
/// x_{k+1} - A_k x_k - B_k v_k (n), and for k >= s the output rows
/// y_k - C_k x_k - D_k v_k (p); x_d = 0 is not a variable.
struct SparseQpLayout {
  std::vector<Eigen::Index> v, y, x;  ///< offsets by model time k (size N + 1), -1 if absent
  std::vector<Eigen::Index> dynamics_row, output_row;  ///< first row by k, -1 if absent
  Eigen::Index variables = 0, rows = 0;
};

SparseQpLayout MakeSparseQpLayout(const NormOptimalProblem& problem);

/// Non-zeros of E (exact zeros of the model are skipped).
void ConstraintTriplets(const NormOptimalProblem& problem, const SparseQpLayout& layout,
                        std::vector<Eigen::Triplet<double>>* triplets);

/// Lower triangle of H in 1/2 z^T H z - g^T z (Q_k on y_k, S_i + R_i on v_k).
void HessianLowerTriplets(const NormOptimalProblem& problem, const SparseQpLayout& layout,
                          std::vector<Eigen::Triplet<double>>* triplets);

/// g: Q_k e_j[k] on y_k, -R_i u_j[i] on v_k, zero on the states.
void LinearTerm(const NormOptimalProblem& problem, const SparseQpLayout& layout,
                const Eigen::Ref<const Eigen::VectorXd>& u,
                const Eigen::Ref<const Eigen::VectorXd>& e, Eigen::VectorXd* g);

/// out = E z (layout.rows entries), without forming E.
void ApplyConstraints(const NormOptimalProblem& problem, const SparseQpLayout& layout,
                      const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::VectorXd* out);
/// out = E^T lambda (layout.variables entries).
void ApplyConstraintsTranspose(const NormOptimalProblem& problem, const SparseQpLayout& layout,
                               const Eigen::Ref<const Eigen::VectorXd>& lambda,
                               Eigen::VectorXd* out);
/// out = H z.
void ApplyHessian(const NormOptimalProblem& problem, const SparseQpLayout& layout,
                  const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::VectorXd* out);
/// Largest diagonal entry of H.
double HessianScale(const NormOptimalProblem& problem);

/// Upper triangle of M = H + rho E^T E in compressed columns (0-based,
/// sorted rows). M is block tridiagonal in the stage blocks
/// z_k = [v_k, y_k, x_{k+1}]; it is assembled stage by stage from dense
/// blocks (explicit zeros inside a block are kept), O(N (n + m + p)^2)
/// entries, without forming E^T E as a sparse product.
struct UpperCsc {
  Eigen::Index size = 0;
  std::vector<int> column_start, row;
  std::vector<double> value;
};
void AssemblePenalisedUpper(const NormOptimalProblem& problem, const SparseQpLayout& layout,
                            double rho, UpperCsc* out);

/// du (Nf m) gathered from z.
void ExtractInputs(const NormOptimalProblem& problem, const SparseQpLayout& layout,
                   const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::VectorXd* du);

}  // namespace ilc::design::internal
