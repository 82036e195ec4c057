#pragma once
// One interface for the learning laws: after trial j the law maps the
// trial's data to the input of trial j+1,
//
//   u_{j+1} = f(u_j, e_j [, y_j]).
//
// Signals are N x channels matrices, one row per sample k = 0..N-1 and one
// column per channel:
//  - u_j (N x c): the input (correction) applied in trial j, in the units
//    of the law's input channels;
//  - e_j (N x p): the tracking error r - y_j of trial j (outputs' units);
//  - y_j (N x p): the measured output of trial j, or an empty (0 x 0)
//    matrix. Only laws with NeedsOutput() (norm-optimal with output
//    bounds) use it.
// The supervector of a signal (lifted.h) is its rows stacked,
// [x[0]; x[1]; ...; x[N-1]]; ToSupervector / FromSupervector convert.
//
// The laws (each built once, then Update once per trial):
//  - SerialLaw: the serial plant-inverse law of serial_ilc.h on c = p
//    channels, u_{j+1} = Q [u_j + g L e_j] or Q u_j + g L Q e_j (paper
//    eq. 12 and its filter-first variant).
//  - NormOptimalLaw: NormOptimalIlc (norm_optimal.h) with any backend and
//    constraints, u_{j+1} = u_j + (G^T Q G + S + R)^-1 (G^T Q e_j - R u_j)
//    (Amann, Owens, Rogers 1996, eq. 8) or the bounded QP.
//  - GradientLaw: u_{j+1} = u_j + step G^T e_j, the steepest descent of
//    |e_{j+1}|^2 / 2 on the lifted model G (c inputs, p outputs); G^T is
//    applied by the adjoint simulation of lifted.h, never as a matrix.
//    Monotone on the model for 0 < step < 2 / sigma_max(G)^2.
//  - PdLaw: the PD-type law with a preview of d samples,
//      u_{j+1}[k] = u_j[k] + Kp e_j[k+d] + Kd (e_j[k+d] - e_j[k+d-1]),
//    for k + d <= N - 1, u unchanged at the last d samples; Kp, Kd c x p.
//    PdLawMatrix gives the same map as a sparse (N c) x (N p) matrix.
//
// Update checks the sizes and finiteness of its arguments (naming u_j,
// e_j or y_j and the sizes) and throws std::invalid_argument; a solver
// that does not succeed is an outcome in the summary, not an exception.

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <optional>
#include <string>

#include "ilc/core/lti.h"
#include "ilc/design/lifted.h"
#include "ilc/design/norm_optimal.h"
#include "ilc/design/serial_ilc.h"

namespace ilc::design {

/// The supervector [x[0]; ...; x[N-1]] (N c entries) of an N x c signal.
Eigen::VectorXd ToSupervector(const Eigen::Ref<const Eigen::MatrixXd>& x);
/// The N x c signal of a supervector of N c entries.
/// @throws std::invalid_argument if v.size() != N c.
Eigen::MatrixXd FromSupervector(const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Index samples,
                                Eigen::Index channels);
/// The same into *v (resized to N c) and *x (resized to samples x
/// channels): no allocation when they have that size already, as in the
/// laws' updates from trial to trial. The argument and the result must not
/// share storage.
void ToSupervector(const Eigen::Ref<const Eigen::MatrixXd>& x, Eigen::VectorXd* v);
void FromSupervector(const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Index samples,
                     Eigen::Index channels, Eigen::MatrixXd* x);

/// What one Update did.
struct LearningLawSummary {
  enum class Status {
    kNotRun,         ///< Update has not run
    kUpdated,        ///< u_{j+1} computed (a norm-optimal solve reached its optimum)
    kMaxIterations,  ///< the solver stopped at its iteration limit; u_{j+1} is its last iterate
    kInfeasible,     ///< the constraints admit no u_{j+1}; u_{j+1} = u_j
    kFailed,         ///< numerical failure; u_{j+1} = u_j
  };
  Status status = Status::kNotRun;
  std::string message;
  double time_s = 0.0;  ///< wall time of the update, s
  /// Norm-optimal laws: the backend's own summary (termination,
  /// iterations, residual, Ipopt details). Empty for the other laws.
  std::optional<NormOptimalSummary> norm_optimal;

  /// kUpdated or kMaxIterations: u_{j+1} is the law's answer.
  bool IsUsable() const { return status == Status::kUpdated || status == Status::kMaxIterations; }
  /// e.g. "gradient: updated, 0.0001 s" or the norm-optimal backend's report.
  std::string BriefReport() const;
};
const char* ToString(LearningLawSummary::Status status);

/// A learning law u_{j+1} = f(u_j, e_j [, y_j]) on N samples, c input and
/// p output channels. Not thread-safe: a law may keep state between
/// trials (a warm start).
class LearningLaw {
 public:
  virtual ~LearningLaw() = default;

  /// "plant-inverse", "norm-optimal", "gradient" or "pd".
  virtual const char* name() const = 0;
  /// N, or 0 if the law takes trials of any length.
  virtual Eigen::Index samples() const = 0;
  virtual Eigen::Index inputs() const = 0;   ///< c
  virtual Eigen::Index outputs() const = 0;  ///< p
  /// True if Update needs the measured output y_j.
  virtual bool NeedsOutput() const { return false; }

  /// u_{j+1} from trial j: u_j N x c, e_j N x p, y_j N x p or 0 x 0 (when
  /// !NeedsOutput()). *u_next is resized to N x c and may be u_j itself.
  /// @throws std::invalid_argument naming the argument on a wrong size, a
  ///         non-finite entry, a missing y_j or a null u_next.
  LearningLawSummary Update(const Eigen::Ref<const Eigen::MatrixXd>& u_j,
                            const Eigen::Ref<const Eigen::MatrixXd>& e_j,
                            const Eigen::Ref<const Eigen::MatrixXd>& y_j, Eigen::MatrixXd* u_next);

 protected:
  /// The law's own update after the arguments were checked.
  virtual LearningLawSummary DoUpdate(const Eigen::Ref<const Eigen::MatrixXd>& u_j,
                                      const Eigen::Ref<const Eigen::MatrixXd>& e_j,
                                      const Eigen::Ref<const Eigen::MatrixXd>& y_j,
                                      Eigen::MatrixXd* u_next) = 0;
};

/// The serial plant-inverse law on the channels of a SerialIlc (c = p =
/// number of channels; column i of u and e is channel i).
class SerialLaw final : public LearningLaw {
 public:
  explicit SerialLaw(SerialIlc law);
  const char* name() const override { return "plant-inverse"; }
  Eigen::Index samples() const override { return 0; }
  Eigen::Index inputs() const override;
  Eigen::Index outputs() const override { return inputs(); }
  const SerialIlc& law() const { return law_; }

 protected:
  LearningLawSummary DoUpdate(const Eigen::Ref<const Eigen::MatrixXd>& u_j,
                              const Eigen::Ref<const Eigen::MatrixXd>& e_j,
                              const Eigen::Ref<const Eigen::MatrixXd>& y_j,
                              Eigen::MatrixXd* u_next) override;

 private:
  SerialIlc law_;
};

/// Everything a NormOptimalLaw is built from.
struct NormOptimalLawOptions {
  NormOptimalOptions solver;           ///< backend and its settings
  NormOptimalWeights weights;          ///< Q (p x p blocks, not zero), S and R (c x c)
  NormOptimalConstraints constraints;  ///< bounds (backends kIpopt, kInteriorPoint), or none
  /// solver.IsValid, weights valid for c inputs, p outputs and N samples,
  /// Q not zero, constraints valid and only with kIpopt or kInteriorPoint.
  bool IsValid(Eigen::Index inputs, Eigen::Index outputs, Eigen::Index samples,
               std::string* why) const;
};

/// Norm-optimal ILC (norm_optimal.h) behind the interface: the lifted
/// model is set up (factored) once at construction.
class NormOptimalLaw final : public LearningLaw {
 public:
  /// @throws std::invalid_argument if !options.IsValid for the system's
  ///         sizes (with the reason) or the problem is singular.
  NormOptimalLaw(const LiftedSystem& system, NormOptimalLawOptions options);

  const char* name() const override { return "norm-optimal"; }
  Eigen::Index samples() const override { return ilc_.system().samples(); }
  Eigen::Index inputs() const override { return ilc_.system().inputs(); }
  Eigen::Index outputs() const override { return ilc_.system().outputs(); }
  bool NeedsOutput() const override { return options_.constraints.HasOutputBounds(); }

  /// Sets the law up again with new weights (same model and constraints),
  /// e.g. a larger S after a trial the model predicted badly. Forgets the
  /// warm start. @throws std::invalid_argument as the constructor.
  const NormOptimalSetupSummary& Reweight(const NormOptimalWeights& weights);

  /// The latest setup.
  const NormOptimalSetupSummary& setup() const { return setup_; }
  const NormOptimalLawOptions& options() const { return options_; }
  const LiftedSystem& system() const { return ilc_.system(); }

 protected:
  LearningLawSummary DoUpdate(const Eigen::Ref<const Eigen::MatrixXd>& u_j,
                              const Eigen::Ref<const Eigen::MatrixXd>& e_j,
                              const Eigen::Ref<const Eigen::MatrixXd>& y_j,
                              Eigen::MatrixXd* u_next) override;

 private:
  NormOptimalLawOptions options_;
  NormOptimalIlc ilc_;
  NormOptimalSetupSummary setup_;
  Eigen::VectorXd u_next_, u_, e_, y_;  // supervector workspace, sized at the first update
};

struct GradientLawOptions {
  /// The step of u_{j+1} = u_j + step G^T e_j, finite and > 0 (units of u^2
  /// per unit of e^2 and G^2).
  double step = 0.0;
  bool IsValid(std::string* why) const;
};

/// The gradient law on a lifted model G (c = G's inputs, p = G's outputs).
class GradientLaw final : public LearningLaw {
 public:
  /// @throws std::invalid_argument if !options.IsValid (with the reason).
  GradientLaw(LiftedSystem model, GradientLawOptions options);
  const char* name() const override { return "gradient"; }
  Eigen::Index samples() const override { return model_.samples(); }
  Eigen::Index inputs() const override { return model_.inputs(); }
  Eigen::Index outputs() const override { return model_.outputs(); }
  const GradientLawOptions& options() const { return options_; }
  const LiftedSystem& model() const { return model_; }

 protected:
  LearningLawSummary DoUpdate(const Eigen::Ref<const Eigen::MatrixXd>& u_j,
                              const Eigen::Ref<const Eigen::MatrixXd>& e_j,
                              const Eigen::Ref<const Eigen::MatrixXd>& y_j,
                              Eigen::MatrixXd* u_next) override;

 private:
  LiftedSystem model_;
  GradientLawOptions options_;
  Eigen::VectorXd e_, gradient_;  // e and G^T e, supervector workspace
};

struct PdLawOptions {
  /// Kp and Kd, c x p (correction inputs x outputs), finite. An empty kd
  /// is zero.
  Eigen::MatrixXd kp, kd;
  /// The preview d in samples, >= 1 (1: one-step preview, for a plant of
  /// relative degree 1).
  int preview = 1;
  /// kp non-empty and finite, kd empty or of kp's size and finite, preview >= 1.
  bool IsValid(std::string* why) const;
};

/// The PD-type law with preview (c = kp.rows(), p = kp.cols()).
class PdLaw final : public LearningLaw {
 public:
  /// @throws std::invalid_argument if !options.IsValid (with the reason).
  explicit PdLaw(PdLawOptions options);
  const char* name() const override { return "pd"; }
  Eigen::Index samples() const override { return 0; }
  Eigen::Index inputs() const override { return options_.kp.rows(); }
  Eigen::Index outputs() const override { return options_.kp.cols(); }
  const PdLawOptions& options() const { return options_; }

 protected:
  LearningLawSummary DoUpdate(const Eigen::Ref<const Eigen::MatrixXd>& u_j,
                              const Eigen::Ref<const Eigen::MatrixXd>& e_j,
                              const Eigen::Ref<const Eigen::MatrixXd>& y_j,
                              Eigen::MatrixXd* u_next) override;

 private:
  PdLawOptions options_;  // kd filled with zeros if given empty
  Eigen::MatrixXd difference_;  // e[k+d] - e[k+d-1], (N - d) x p workspace
};

/// The PD law's map e_j -> u_{j+1} - u_j as a sparse (N c) x (N p) matrix
/// on supervectors (the lifted learning operator L).
/// @throws std::invalid_argument if !options.IsValid or samples < 1.
Eigen::SparseMatrix<double> PdLawMatrix(const PdLawOptions& options, Eigen::Index samples);

}  // namespace ilc::design
