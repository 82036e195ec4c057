#include "ilc/design/learning_law.h"

#include <chrono>
#include <cmath>
#include <sstream>
#include <utility>
#include <vector>

#include "ilc/core/errors.h"

namespace ilc::design {
namespace {

using ::ilc::internal::Fail;

std::string Size(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  return internal::Concat(m.rows(), "x", m.cols());
}

LearningLawSummary::Status FromNormOptimal(NormOptimalSummary::Termination t) {
  using T = NormOptimalSummary::Termination;
  using S = LearningLawSummary::Status;
  switch (t) {
    case T::kSolved:
      return S::kUpdated;
    case T::kMaxIterations:
      return S::kMaxIterations;
    case T::kInfeasible:
      return S::kInfeasible;
    case T::kFailed:
    case T::kNotRun:
      return S::kFailed;
  }
  return S::kFailed;
}

}  // namespace

Eigen::VectorXd ToSupervector(const Eigen::Ref<const Eigen::MatrixXd>& x) {
  const Eigen::MatrixXd t = x.transpose();
  return Eigen::Map<const Eigen::VectorXd>(t.data(), t.size());
}

Eigen::MatrixXd FromSupervector(const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Index samples,
                                Eigen::Index channels) {
  ILC_CHECK_ARGUMENT(v.size() == samples * channels, "FromSupervector: ", v.size(),
                     " entries, expected N c = ", samples, " x ", channels);
  return Eigen::Map<const Eigen::MatrixXd>(v.data(), channels, samples).transpose();
}

void ToSupervector(const Eigen::Ref<const Eigen::MatrixXd>& x, Eigen::VectorXd* v) {
  ILC_CHECK_ARGUMENT(v != nullptr, "ToSupervector: v is null");
  v->resize(x.size());
  Eigen::Map<Eigen::MatrixXd>(v->data(), x.cols(), x.rows()) = x.transpose();
}

void FromSupervector(const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Index samples,
                     Eigen::Index channels, Eigen::MatrixXd* x) {
  ILC_CHECK_ARGUMENT(x != nullptr, "FromSupervector: x is null");
  ILC_CHECK_ARGUMENT(v.size() == samples * channels, "FromSupervector: ", v.size(),
                     " entries, expected N c = ", samples, " x ", channels);
  x->resize(samples, channels);
  *x = Eigen::Map<const Eigen::MatrixXd>(v.data(), channels, samples).transpose();
}

const char* ToString(LearningLawSummary::Status status) {
  switch (status) {
    case LearningLawSummary::Status::kNotRun:
      return "not run";
    case LearningLawSummary::Status::kUpdated:
      return "updated";
    case LearningLawSummary::Status::kMaxIterations:
      return "max iterations";
    case LearningLawSummary::Status::kInfeasible:
      return "infeasible";
    case LearningLawSummary::Status::kFailed:
      return "failed";
  }
  return "?";
}

std::string LearningLawSummary::BriefReport() const {
  if (norm_optimal) return norm_optimal->BriefReport();
  std::ostringstream os;
  os << ToString(status);
  if (!message.empty()) os << ": " << message;
  os.precision(3);
  os << ", " << time_s << " s";
  return os.str();
}

// ---------------------------------------------------------------- LearningLaw

LearningLawSummary LearningLaw::Update(const Eigen::Ref<const Eigen::MatrixXd>& u_j,
                                       const Eigen::Ref<const Eigen::MatrixXd>& e_j,
                                       const Eigen::Ref<const Eigen::MatrixXd>& y_j,
                                       Eigen::MatrixXd* u_next) {
  const Eigen::Index c = inputs(), p = outputs(), n = samples();
  ILC_CHECK_ARGUMENT(u_next != nullptr, name(), " law: u_next is null");
  ILC_CHECK_ARGUMENT(u_j.cols() == c && u_j.rows() >= 1 && (n == 0 || u_j.rows() == n), name(),
                     " law: u_j is ", Size(u_j), ", expected ",
                     (n == 0 ? std::string("N") : std::to_string(n)), " x ", c,
                     " (samples x input channels)");
  ILC_CHECK_ARGUMENT(e_j.rows() == u_j.rows() && e_j.cols() == p, name(), " law: e_j is ",
                     Size(e_j), ", expected ", u_j.rows(), " x ", p,
                     " (the samples of u_j x output channels)");
  ILC_CHECK_ARGUMENT(u_j.allFinite(), name(), " law: u_j holds NaN or infinite entries");
  ILC_CHECK_ARGUMENT(e_j.allFinite(), name(), " law: e_j holds NaN or infinite entries");
  if (NeedsOutput()) {
    ILC_CHECK_ARGUMENT(y_j.rows() == u_j.rows() && y_j.cols() == p, name(), " law: y_j is ",
                       Size(y_j), ", expected ", u_j.rows(), " x ", p,
                       " (the measured output, needed for output bounds)");
    ILC_CHECK_ARGUMENT(y_j.allFinite(), name(), " law: y_j holds NaN or infinite entries");
  } else {
    ILC_CHECK_ARGUMENT(y_j.size() == 0 || (y_j.rows() == u_j.rows() && y_j.cols() == p), name(),
                       " law: y_j is ", Size(y_j), ", expected ", u_j.rows(), " x ", p,
                       " or empty (this law does not use it)");
  }
  const auto start = std::chrono::steady_clock::now();
  LearningLawSummary summary = DoUpdate(u_j, e_j, y_j, u_next);
  if (!summary.norm_optimal) {
    summary.time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return summary;
}

// ---------------------------------------------------------------- SerialLaw

SerialLaw::SerialLaw(SerialIlc law) : law_(std::move(law)) {}

Eigen::Index SerialLaw::inputs() const { return static_cast<Eigen::Index>(law_.channels().size()); }

LearningLawSummary SerialLaw::DoUpdate(const Eigen::Ref<const Eigen::MatrixXd>& u_j,
                                       const Eigen::Ref<const Eigen::MatrixXd>& e_j,
                                       const Eigen::Ref<const Eigen::MatrixXd>& /*y_j*/,
                                       Eigen::MatrixXd* u_next) {
  *u_next = law_.Update(u_j, e_j);
  LearningLawSummary s;
  s.status = LearningLawSummary::Status::kUpdated;
  return s;
}

// ---------------------------------------------------------------- NormOptimalLaw

bool NormOptimalLawOptions::IsValid(Eigen::Index inputs, Eigen::Index outputs, Eigen::Index samples,
                                    std::string* why) const {
  std::string reason;
  if (!solver.IsValid(&reason)) return Fail(why, "solver: " + reason);
  if (!weights.Q.IsValid(outputs, samples, &reason)) return Fail(why, "weights.Q: " + reason);
  if (weights.Q.IsZero()) return Fail(why, "weights.Q must not be zero");
  if (!weights.S.IsValid(inputs, samples, &reason)) return Fail(why, "weights.S: " + reason);
  if (!weights.R.IsValid(inputs, samples, &reason)) return Fail(why, "weights.R: " + reason);
  if (!constraints.IsValid(inputs, outputs, &reason)) return Fail(why, "constraints: " + reason);
  if (!constraints.empty() && solver.backend != NormOptimalBackend::kIpopt &&
      solver.backend != NormOptimalBackend::kInteriorPoint) {
    return Fail(why, internal::Concat("constraints need backend ipm or ipopt, got ",
                                      ToString(solver.backend)));
  }
  return true;
}

NormOptimalLaw::NormOptimalLaw(const LiftedSystem& system, NormOptimalLawOptions options)
    : options_(std::move(options)), ilc_(options_.solver) {
  std::string why;
  ILC_CHECK_ARGUMENT(options_.IsValid(system.inputs(), system.outputs(), system.samples(), &why),
                     "norm-optimal law: ", why);
  setup_ = ilc_.Setup(system, options_.weights, options_.constraints);
}

const NormOptimalSetupSummary& NormOptimalLaw::Reweight(const NormOptimalWeights& weights) {
  NormOptimalLawOptions next = options_;
  next.weights = weights;
  std::string why;
  ILC_CHECK_ARGUMENT(next.IsValid(inputs(), outputs(), samples(), &why), "norm-optimal law: ", why);
  options_ = std::move(next);
  const LiftedSystem system = ilc_.system();  // Setup discards the one it holds
  setup_ = ilc_.Setup(system, options_.weights, options_.constraints);
  return setup_;
}

LearningLawSummary NormOptimalLaw::DoUpdate(const Eigen::Ref<const Eigen::MatrixXd>& u_j,
                                            const Eigen::Ref<const Eigen::MatrixXd>& e_j,
                                            const Eigen::Ref<const Eigen::MatrixXd>& y_j,
                                            Eigen::MatrixXd* u_next) {
  ToSupervector(u_j, &u_);
  ToSupervector(e_j, &e_);
  if (NeedsOutput()) ToSupervector(y_j, &y_);
  const NormOptimalSummary update =
      NeedsOutput() ? ilc_.Update(u_, e_, y_, &u_next_) : ilc_.Update(u_, e_, &u_next_);
  FromSupervector(u_next_, u_j.rows(), u_j.cols(), u_next);
  LearningLawSummary s;
  s.status = FromNormOptimal(update.termination);
  s.message = update.message;
  s.time_s = update.time_s;
  s.norm_optimal = update;
  return s;
}

// ---------------------------------------------------------------- GradientLaw

bool GradientLawOptions::IsValid(std::string* why) const {
  if (!(std::isfinite(step) && step > 0.0)) {
    return Fail(why, internal::Concat("step must be finite and > 0, got ", step));
  }
  return true;
}

GradientLaw::GradientLaw(LiftedSystem model, GradientLawOptions options)
    : model_(std::move(model)), options_(options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options_.IsValid(&why), "gradient law: ", why);
}

LearningLawSummary GradientLaw::DoUpdate(const Eigen::Ref<const Eigen::MatrixXd>& u_j,
                                         const Eigen::Ref<const Eigen::MatrixXd>& e_j,
                                         const Eigen::Ref<const Eigen::MatrixXd>& /*y_j*/,
                                         Eigen::MatrixXd* u_next) {
  ToSupervector(e_j, &e_);
  model_.ApplyTranspose(e_, &gradient_);
  if (u_next->data() != u_j.data()) *u_next = u_j;
  *u_next +=
      options_.step * Eigen::Map<const Eigen::MatrixXd>(gradient_.data(), u_j.cols(), u_j.rows())
                          .transpose();
  LearningLawSummary s;
  s.status = LearningLawSummary::Status::kUpdated;
  return s;
}

// ---------------------------------------------------------------- PdLaw

bool PdLawOptions::IsValid(std::string* why) const {
  if (kp.size() == 0) return Fail(why, "kp must not be empty (c x p)");
  if (!kp.allFinite()) return Fail(why, "kp must be finite");
  if (kd.size() > 0 && (kd.rows() != kp.rows() || kd.cols() != kp.cols())) {
    return Fail(why, internal::Concat("kd is ", Size(kd), " and kp ", Size(kp),
                                      ", expected the same c x p"));
  }
  if (!kd.allFinite()) return Fail(why, "kd must be finite");
  if (preview < 1) return Fail(why, internal::Concat("preview must be >= 1, got ", preview));
  return true;
}

PdLaw::PdLaw(PdLawOptions options) : options_(std::move(options)) {
  std::string why;
  ILC_CHECK_ARGUMENT(options_.IsValid(&why), "pd law: ", why);
  if (options_.kd.size() == 0)
    options_.kd = Eigen::MatrixXd::Zero(options_.kp.rows(), options_.kp.cols());
}

// Two matrix products per trial instead of a loop over samples with row
// temporaries.
LearningLawSummary PdLaw::DoUpdate(const Eigen::Ref<const Eigen::MatrixXd>& u_j,
                                   const Eigen::Ref<const Eigen::MatrixXd>& e,
                                   const Eigen::Ref<const Eigen::MatrixXd>& /*y_j*/,
                                   Eigen::MatrixXd* u) {
  if (u->data() != u_j.data()) *u = u_j;
  const Eigen::Index n = e.rows(), d = options_.preview;
  LearningLawSummary s;
  s.status = LearningLawSummary::Status::kUpdated;
  if (d >= n) return s;
  const Eigen::Index rows = n - d;
  u->topRows(rows).noalias() += e.middleRows(d, rows) * options_.kp.transpose();
  difference_ = e.middleRows(d, rows) - e.middleRows(d - 1, rows);
  u->topRows(rows).noalias() += difference_ * options_.kd.transpose();
  return s;
}

Eigen::SparseMatrix<double> PdLawMatrix(const PdLawOptions& options, Eigen::Index n) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "PdLawMatrix: ", why);
  ILC_CHECK_ARGUMENT(n >= 1, "PdLawMatrix: samples must be >= 1, got ", n);
  const Eigen::Index c = options.kp.rows(), p = options.kp.cols(), d = options.preview;
  const Eigen::MatrixXd kd = options.kd.size() > 0 ? options.kd : Eigen::MatrixXd::Zero(c, p);
  std::vector<Eigen::Triplet<double>> entries;
  for (Eigen::Index k = 0; k + d < n; ++k) {
    for (Eigen::Index l = 0; l < c; ++l) {
      for (Eigen::Index q = 0; q < p; ++q) {
        entries.emplace_back(k * c + l, (k + d) * p + q, options.kp(l, q) + kd(l, q));
        entries.emplace_back(k * c + l, (k + d - 1) * p + q, -kd(l, q));
      }
    }
  }
  Eigen::SparseMatrix<double> m(n * c, n * p);
  m.setFromTriplets(entries.begin(), entries.end());
  return m;
}

}  // namespace ilc::design
