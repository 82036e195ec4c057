#include "ilc/design/norm_optimal.h"

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "ilc/core/errors.h"
#include "norm_optimal_internal.h"

namespace ilc::design {
namespace {

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// S + R as one weight; constant if both are.
Weight Sum(const Weight& a, const Weight& b, Eigen::Index samples) {
  if (a.IsZero()) return b;
  if (b.IsZero()) return a;
  if (a.IsConstant() && b.IsConstant()) return Weight::Block(a.At(0) + b.At(0));
  std::vector<Eigen::MatrixXd> blocks(static_cast<std::size_t>(samples));
  for (Eigen::Index k = 0; k < samples; ++k)
    blocks[static_cast<std::size_t>(k)] = a.At(k) + b.At(k);
  return Weight::BlockPerSample(std::move(blocks));
}

}  // namespace

const char* ToString(NormOptimalSummary::Termination termination) {
  using T = NormOptimalSummary::Termination;
  switch (termination) {
    case T::kNotRun:
      return "not run";
    case T::kSolved:
      return "solved";
    case T::kMaxIterations:
      return "maximum iterations";
    case T::kInfeasible:
      return "infeasible";
    case T::kFailed:
      return "failed";
  }
  return "unknown";
}

std::string NormOptimalSetupSummary::BriefReport() const {
  std::ostringstream os;
  os << "norm-optimal setup (" << ToString(backend) << "): " << variables << " variables, "
     << time_s * 1e3 << " ms";
  if (factor_nonzeros > 0) os << ", factor nnz " << factor_nonzeros;
  if (backend == NormOptimalBackend::kRiccati) os << ", " << riccati_stages << " Riccati stages";
  return os.str();
}

std::string NormOptimalSummary::BriefReport() const {
  std::ostringstream os;
  os << "norm-optimal update (" << ToString(backend) << "): " << ToString(termination);
  if (iterations > 0) os << ", " << iterations << " iterations";
  if (!std::isnan(residual)) os << ", residual " << residual;
  if (!std::isnan(predicted_error_norm)) os << ", |e_next| " << predicted_error_norm;
  os << ", " << time_s * 1e3 << " ms";
  if (!message.empty()) os << ": " << message;
  return os.str();
}

// ----------------------------------------------------------- NormOptimalIlc

struct NormOptimalIlc::Impl {
  explicit Impl(const LiftedSystem& system) : problem(system) {}
  internal::NormOptimalProblem problem;
  std::unique_ptr<internal::Backend> backend;
  // Work vectors for the residual (allocated once).
  Eigen::VectorXd du, du_full, dy, w, w0, a, a0;
};

NormOptimalIlc::NormOptimalIlc(NormOptimalOptions options) : options_(std::move(options)) {
  std::string why;
  ILC_CHECK_ARGUMENT(options_.IsValid(&why), "NormOptimalOptions: ", why);
}

NormOptimalIlc::~NormOptimalIlc() = default;
NormOptimalIlc::NormOptimalIlc(NormOptimalIlc&&) noexcept = default;
NormOptimalIlc& NormOptimalIlc::operator=(NormOptimalIlc&&) noexcept = default;

const LiftedSystem& NormOptimalIlc::system() const {
  if (!impl_) throw std::logic_error("NormOptimalIlc::system: call Setup first");
  return impl_->problem.system;
}

void NormOptimalIlc::ResetWarmStart() {
  if (impl_ && impl_->backend) impl_->backend->ResetWarmStart();
}

NormOptimalSetupSummary NormOptimalIlc::Setup(const StateSpace& model, Eigen::Index samples,
                                              const NormOptimalWeights& weights,
                                              const NormOptimalConstraints& constraints,
                                              const LiftedSystemOptions& lifting) {
  return Setup(LiftedSystem(model, samples, lifting), weights, constraints);
}

NormOptimalSetupSummary NormOptimalIlc::Setup(const LiftedSystem& system,
                                              const NormOptimalWeights& weights,
                                              const NormOptimalConstraints& constraints) {
  const auto start = std::chrono::steady_clock::now();
  impl_.reset();
  const Eigen::Index N = system.samples(), m = system.inputs(), p = system.outputs();
  std::string why;
  ILC_CHECK_ARGUMENT(weights.Q.IsValid(p, N, &why), "NormOptimalWeights.Q: ", why);
  ILC_CHECK_ARGUMENT(weights.S.IsValid(m, N, &why), "NormOptimalWeights.S: ", why);
  ILC_CHECK_ARGUMENT(weights.R.IsValid(m, N, &why), "NormOptimalWeights.R: ", why);
  ILC_CHECK_ARGUMENT(!weights.Q.IsZero(), "NormOptimalWeights.Q must not be zero (the error would ",
                     "not be weighted)");
  ILC_CHECK_ARGUMENT(constraints.IsValid(m, p, &why), "NormOptimalConstraints: ", why);
  ILC_CHECK_ARGUMENT(constraints.empty() || options_.backend == NormOptimalBackend::kIpopt ||
                         options_.backend == NormOptimalBackend::kInteriorPoint,
                     "NormOptimalIlc: constraints need backend kIpopt or kInteriorPoint, got backend ",
                     ToString(options_.backend));
  ILC_CHECK_ARGUMENT(system.shift() < N, "NormOptimalIlc: the shift s = r + d = ", system.shift(),
                     " leaves no input in the ", N, "-sample trial");

  auto impl = std::make_unique<Impl>(system);
  internal::NormOptimalProblem& pr = impl->problem;
  pr.Q = weights.Q;
  pr.R = weights.R;
  pr.SR = Sum(weights.S, weights.R, N);
  pr.constraints = constraints;
  pr.N = N;
  pr.n = system.states();
  pr.m = m;
  pr.p = p;
  pr.d = system.input_delay();
  pr.r = system.relative_degree();
  pr.s = system.shift();
  pr.free_inputs = N - pr.s;

  switch (options_.backend) {
    case NormOptimalBackend::kRiccati:
      impl->backend = internal::MakeRiccatiBackend(options_);
      break;
    case NormOptimalBackend::kCholmod:
      impl->backend = internal::MakeCholmodBackend(options_);
      break;
    case NormOptimalBackend::kDenseReference:
      impl->backend = internal::MakeDenseBackend(options_);
      break;
    case NormOptimalBackend::kIpopt:
      impl->backend = internal::MakeIpoptBackend(options_);
      break;
    case NormOptimalBackend::kInteriorPoint:
      impl->backend = internal::MakeInteriorPointBackend(options_);
      break;
  }
  NormOptimalSetupSummary summary;
  summary.backend = options_.backend;
  summary.variables = pr.free_inputs * m;
  impl->backend->Setup(pr, &summary);
  impl->du.resize(pr.free_inputs * m);
  impl_ = std::move(impl);
  summary.time_s = Seconds(start);
  return summary;
}

NormOptimalSummary NormOptimalIlc::Update(const Eigen::Ref<const Eigen::VectorXd>& u_j,
                                          const Eigen::Ref<const Eigen::VectorXd>& e_j,
                                          Eigen::VectorXd* u_next) {
  ILC_CHECK_ARGUMENT(!impl_ || !impl_->problem.constraints.HasOutputBounds(),
                     "NormOptimalIlc::Update: output bounds are set; pass the measured output y_j");
  return Update(u_j, e_j, Eigen::VectorXd(), u_next);
}

NormOptimalSummary NormOptimalIlc::Update(const Eigen::Ref<const Eigen::VectorXd>& u_j,
                                          const Eigen::Ref<const Eigen::VectorXd>& e_j,
                                          const Eigen::Ref<const Eigen::VectorXd>& y_j,
                                          Eigen::VectorXd* u_next) {
  const auto start = std::chrono::steady_clock::now();
  ILC_CHECK_ARGUMENT(impl_ != nullptr, "NormOptimalIlc::Update: call Setup first");
  ILC_CHECK_ARGUMENT(u_next != nullptr, "NormOptimalIlc::Update: u_next is null");
  Impl& im = *impl_;
  const internal::NormOptimalProblem& pr = im.problem;
  ILC_CHECK_ARGUMENT(u_j.size() == pr.N * pr.m,
                     "NormOptimalIlc::Update: u_j must have N m = ", pr.N * pr.m,
                     " entries (N = ", pr.N, ", m = ", pr.m, "), got ", u_j.size());
  ILC_CHECK_ARGUMENT(e_j.size() == pr.N * pr.p,
                     "NormOptimalIlc::Update: e_j must have N p = ", pr.N * pr.p,
                     " entries (N = ", pr.N, ", p = ", pr.p, "), got ", e_j.size());
  ILC_CHECK_ARGUMENT(u_j.allFinite() && e_j.allFinite(),
                     "NormOptimalIlc::Update: u_j or e_j holds NaN or infinite entries");
  if (pr.constraints.HasOutputBounds()) {
    ILC_CHECK_ARGUMENT(y_j.size() == pr.N * pr.p, "NormOptimalIlc::Update: output bounds need y_j ",
                       "with N p = ", pr.N * pr.p, " entries, got ", y_j.size());
    ILC_CHECK_ARGUMENT(y_j.allFinite(),
                       "NormOptimalIlc::Update: y_j holds NaN or infinite entries");
  }

  NormOptimalSummary summary;
  summary.backend = options_.backend;
  im.backend->Solve(u_j, e_j, y_j, &im.du, &summary);
  *u_next = u_j;
  const bool usable = summary.termination == NormOptimalSummary::Termination::kSolved ||
                      summary.termination == NormOptimalSummary::Termination::kMaxIterations;
  if (usable) u_next->head(pr.free_inputs * pr.m) += im.du;

  if (options_.compute_residual && usable) {
    // grad J/2 = -G_w^T Q (e_j - G du) + (S + R) du + R u_j on the free inputs.
    im.du_full.setZero(pr.N * pr.m);
    im.du_full.head(pr.free_inputs * pr.m) = im.du;
    pr.system.Apply(im.du_full, &im.dy);
    im.w.setZero(pr.N * pr.p);
    im.w0.setZero(pr.N * pr.p);
    double e_norm2 = 0.0;
    for (Eigen::Index k = 0; k < pr.N; ++k) {
      const auto next = e_j.segment(k * pr.p, pr.p) - im.dy.segment(k * pr.p, pr.p);
      e_norm2 += next.squaredNorm();
      if (pr.HasOutput(k)) {
        im.w.segment(k * pr.p, pr.p).noalias() = pr.Q.At(k) * next;
        im.w0.segment(k * pr.p, pr.p).noalias() = pr.Q.At(k) * e_j.segment(k * pr.p, pr.p);
      }
    }
    summary.predicted_error_norm = std::sqrt(e_norm2);
    pr.system.ApplyTranspose(im.w, &im.a);
    pr.system.ApplyTranspose(im.w0, &im.a0);
    // Scale: the gradient's terms at du = 0 and at du.
    double worst = 0.0, scale = im.a0.head(pr.free_inputs * pr.m).cwiseAbs().maxCoeff();
    Eigen::VectorXd term_sr(pr.m), term_r(pr.m);
    for (Eigen::Index i = 0; i < pr.free_inputs; ++i) {
      const auto dui = im.du.segment(i * pr.m, pr.m);
      term_sr.setZero();
      term_r.setZero();
      if (!pr.SR.IsZero()) term_sr.noalias() = pr.SR.At(i) * dui;
      if (!pr.R.IsZero()) term_r.noalias() = pr.R.At(i) * u_j.segment(i * pr.m, pr.m);
      const auto ai = im.a.segment(i * pr.m, pr.m);
      worst = std::max(worst, (term_sr + term_r - ai).cwiseAbs().maxCoeff());
      scale = std::max({scale, ai.cwiseAbs().maxCoeff(), term_sr.cwiseAbs().maxCoeff(),
                        term_r.cwiseAbs().maxCoeff()});
    }
    if (pr.constraints.empty()) {
      summary.residual = scale > 0.0 ? worst / scale : worst;
    }
  }
  summary.time_s = Seconds(start);
  return summary;
}

}  // namespace ilc::design
