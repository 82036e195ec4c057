// Norm-optimal ILC on lifted systems: setup and per-trial cost of every
// backend against trial length N, states n and channels m.
//
// Models are seeded random stable MIMO systems with p = m outputs:
// A = U diag(rotation blocks) U^T with U orthogonal and eigenvalue radii in
// [0.5, 0.95] (spectral radius 0.95), B and C Gaussian / sqrt(n), D = 0
// (relative degree 1). LTV cases rotate the eigenvalues and scale B
// smoothly along the trial (A_k stays normal with radius <= 0.95). The
// reference is a smooth multi-sine in t = k / N, so its shape does not
// depend on N. Weights Q = I, S = 1e-3 I, R = 0.
//
// Every case reports the counters samples, states, channels, ltv,
// time_per_sample (s), bytes (peak heap above the case's baseline, see
// memory.h) and bytes_per_sample; trials also report allocs_per_trial and
// grad_residual, the first-order optimality residual of du computed here
// from the lifted model (|grad J|_inf / |G^T Q e|_inf), an independent
// check that the timed solve is the solution. Ipopt cases report
// ipopt_iterations and active_fraction (share of bounds active at the
// solution). See README.md for the grid and scripts/benchmarks.sh to run.

#include <benchmark/benchmark.h>
#include <dlfcn.h>
#include <sched.h>

#include <nlohmann/json.hpp>

#include <Eigen/Core>
#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <ctime>
#include <memory>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <regex>
#include <numbers>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "ilc/core/lti.h"
#include "ilc/plot/plot.h"
#include "ilc/design/lifted.h"
#include "ilc/design/norm_optimal.h"
#include "memory.h"

namespace {

using ilc::design::LiftedSystem;
using ilc::design::LtvSystem;
using ilc::design::NormOptimalBackend;
using ilc::design::NormOptimalConstraints;
using ilc::design::NormOptimalIlc;
using ilc::design::NormOptimalOptions;
using ilc::design::NormOptimalSummary;
using ilc::design::NormOptimalWeights;
using ilc::design::Weight;

constexpr double kSpectralRadius = 0.95;
constexpr double kSWeight = 1e-3;

// ------------------------------------------------------------ test problems

struct Case {
  Eigen::Index N = 0, n = 0, m = 0;
  bool ltv = false;
};

Case CaseOf(const benchmark::State& state) {
  return {state.range(0), state.range(1), state.range(2), state.range(3) != 0};
}

// Eigenvalue blocks of A: radii in [0.5, 0.95] (the first exactly 0.95),
// angles in [0.02, 0.6] rad per sample.
struct Spectrum {
  std::vector<double> radius, angle;
};

struct Model {
  Eigen::MatrixXd U, B, C;
  Spectrum spectrum;
};

Model RandomModel(Eigen::Index n, Eigen::Index m, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform;
  auto gaussian = [&](Eigen::Index rows, Eigen::Index cols) {
    Eigen::MatrixXd M(rows, cols);
    for (Eigen::Index j = 0; j < cols; ++j) {
      for (Eigen::Index i = 0; i < rows; ++i) M(i, j) = normal(rng);
    }
    return M;
  };
  Model model;
  model.U = Eigen::HouseholderQR<Eigen::MatrixXd>(gaussian(n, n)).householderQ();
  const double scale = 1.0 / std::sqrt(static_cast<double>(n));
  model.B = gaussian(n, m) * scale;
  model.C = gaussian(m, n) * scale;
  for (Eigen::Index i = 0; i < (n + 1) / 2; ++i) {
    model.spectrum.radius.push_back(i == 0 ? kSpectralRadius : 0.5 + 0.45 * uniform(rng));
    model.spectrum.angle.push_back(0.02 + 0.58 * uniform(rng));
  }
  return model;
}

// U blockdiag(r_i R(angle_i * stretch)) U^T; an odd n ends with the real
// eigenvalue r_last.
Eigen::MatrixXd StateMatrix(const Model& model, double stretch) {
  const Eigen::Index n = model.U.rows();
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; 2 * i < n; ++i) {
    const double r = model.spectrum.radius[static_cast<std::size_t>(i)];
    const double a = model.spectrum.angle[static_cast<std::size_t>(i)] * stretch;
    if (2 * i + 1 < n) {
      L.block(2 * i, 2 * i, 2, 2) << r * std::cos(a), -r * std::sin(a), r * std::sin(a),
          r * std::cos(a);
    } else {
      L(2 * i, 2 * i) = r;
    }
  }
  return model.U * L * model.U.transpose();
}

ilc::StateSpace LtiModel(const Model& model, double input_gain = 1.0) {
  ilc::StateSpace sys;
  sys.A = StateMatrix(model, 1.0);
  sys.B = input_gain * model.B;
  sys.C = model.C;
  sys.D = Eigen::MatrixXd::Zero(model.C.rows(), model.B.cols());
  sys.sample_time = 1e-3;
  return sys;
}

LtvSystem LtvModel(const Model& model, Eigen::Index N) {
  LtvSystem sys;
  sys.sample_time = 1e-3;
  const auto count = static_cast<std::size_t>(N);
  sys.A.reserve(count);
  sys.B.reserve(count);
  sys.C.assign(count, model.C);
  sys.D.assign(count, Eigen::MatrixXd::Zero(model.C.rows(), model.B.cols()));
  for (Eigen::Index k = 0; k < N; ++k) {
    const double phase = 2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(N);
    sys.A.push_back(StateMatrix(model, 1.0 + 0.3 * std::sin(phase)));
    sys.B.push_back(model.B * (1.0 + 0.2 * std::sin(phase + 1.0)));
  }
  return sys;
}

// The same (n, m) gives the same model for every N and backend.
Model ModelFor(const Case& c) { return RandomModel(c.n, c.m, 7919u * c.n + 104729u * c.m); }

LiftedSystem Lift(const Case& c, const Model& model) {
  if (c.ltv) return LiftedSystem(LtvModel(model, c.N));
  return LiftedSystem(LtiModel(model), c.N);
}

// r_c(t) = sin(pi t)^2 sum_h sin(2 pi f_h t + phi_{c,h}), t = k / N, sample-major.
Eigen::VectorXd Reference(Eigen::Index N, Eigen::Index p) {
  Eigen::VectorXd r(N * p);
  for (Eigen::Index k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) / static_cast<double>(N);
    const double window = std::pow(std::sin(std::numbers::pi * t), 2);
    for (Eigen::Index c = 0; c < p; ++c) {
      double value = 0.0;
      for (int h = 1; h <= 3; ++h) {
        value += std::sin(2.0 * std::numbers::pi * (2.0 * h - 1.0) * t + 0.7 * c + 1.3 * h) / h;
      }
      r[k * p + c] = window * value;
    }
  }
  return r;
}

NormOptimalWeights Weights(Eigen::Index m) {
  NormOptimalWeights w;
  w.Q = Weight::Diagonal(Eigen::VectorXd::Ones(m));
  w.S = Weight::Diagonal(Eigen::VectorXd::Constant(m, kSWeight));
  return w;
}

NormOptimalOptions OptionsFor(NormOptimalBackend backend) {
  NormOptimalOptions options;
  options.backend = backend;
  options.max_dense_entries = 70'000'000;  // lets the dense reference reach N m = 8000
  return options;
}

// |grad J(du)|_inf / |G^T Q e|_inf for Q = I, S = kSWeight I, R = 0 on the
// free inputs: grad = kSWeight du - G_w^T (e - G du), from the lifted model
// alone (two simulations), independent of the backend.
double GradientResidual(const LiftedSystem& sys, const Eigen::VectorXd& u0,
                        const Eigen::VectorXd& e0, const Eigen::VectorXd& u1) {
  const Eigen::Index N = sys.samples(), m = sys.inputs(), p = sys.outputs(), s = sys.shift();
  const Eigen::Index free = (N - s) * m;
  Eigen::VectorXd du = Eigen::VectorXd::Zero(N * m);
  du.head(free) = (u1 - u0).head(free);
  Eigen::VectorXd y, g, g0;
  sys.Apply(du, &y);
  Eigen::VectorXd w = e0 - y;
  w.head(s * p).setZero();
  sys.ApplyTranspose(w, &g);
  Eigen::VectorXd w0 = e0;
  w0.head(s * p).setZero();
  sys.ApplyTranspose(w0, &g0);
  const double scale = g0.head(free).cwiseAbs().maxCoeff();
  return (kSWeight * du.head(free) - g.head(free)).cwiseAbs().maxCoeff() / scale;
}

void SizeCounters(benchmark::State& state, const Case& c) {
  state.counters["samples"] = static_cast<double>(c.N);
  state.counters["states"] = static_cast<double>(c.n);
  state.counters["channels"] = static_cast<double>(c.m);
  state.counters["ltv"] = c.ltv ? 1.0 : 0.0;
  state.counters["time_per_sample"] = benchmark::Counter(
      static_cast<double>(c.N), benchmark::Counter::kIsIterationInvariantRate |
                                    benchmark::Counter::kInvert);
}

void MemoryCounters(benchmark::State& state, const Case& c, double peak_bytes) {
  if (!ilc::bench::HeapCounting()) return;
  state.counters["bytes"] = benchmark::Counter(peak_bytes, benchmark::Counter::kDefaults,
                                               benchmark::Counter::kIs1024);
  state.counters["bytes_per_sample"] = peak_bytes / static_cast<double>(c.N);
}

// ------------------------------------------------------------- constraints

enum class Bounds { kNone, kBox, kRate };

const char* ToString(Bounds bounds) {
  switch (bounds) {
    case Bounds::kNone: return "none";
    case Bounds::kBox: return "box";
    case Bounds::kRate: return "rate";
  }
  return "unknown";
}

// The q-quantile of v (0 <= q <= 1).
double Quantile(std::vector<double> v, double q) {
  const auto at = static_cast<std::ptrdiff_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + at, v.end());
  return v[static_cast<std::size_t>(at)];
}

// Bounds from the unconstrained optimum u1 (free inputs only): the box
// keeps the central 76 % of each channel's values, the rate bound the
// smallest 76 % of |u[i+1] - u[i]|. Tuned so that 20-40 % of the bounds are
// active at the constrained solution (reported as active_fraction).
NormOptimalConstraints MakeConstraints(Bounds bounds, const Eigen::VectorXd& u1, Eigen::Index m,
                                       Eigen::Index free_inputs) {
  NormOptimalConstraints con;
  if (bounds == Bounds::kNone) return con;
  if (bounds == Bounds::kBox) {
    con.u_min.resize(m);
    con.u_max.resize(m);
  } else {
    con.rate_min.resize(m);
    con.rate_max.resize(m);
  }
  for (Eigen::Index c = 0; c < m; ++c) {
    std::vector<double> values;
    for (Eigen::Index i = 0; i < free_inputs; ++i) {
      if (bounds == Bounds::kBox) {
        values.push_back(u1[i * m + c]);
      } else if (i + 1 < free_inputs) {
        values.push_back(std::abs(u1[(i + 1) * m + c] - u1[i * m + c]));
      }
    }
    if (bounds == Bounds::kBox) {
      con.u_min[c] = Quantile(values, 0.12);
      con.u_max[c] = Quantile(values, 0.88);
    } else {
      con.rate_max[c] = Quantile(values, 0.76);
      con.rate_min[c] = -con.rate_max[c];
    }
  }
  return con;
}

// Share of the box (or rate) bounds on the free inputs that are active at u.
double ActiveFraction(Bounds bounds, const NormOptimalConstraints& con, const Eigen::VectorXd& u,
                      Eigen::Index m, Eigen::Index free_inputs) {
  Eigen::Index active = 0, total = 0;
  for (Eigen::Index c = 0; c < m; ++c) {
    const double lo = bounds == Bounds::kBox ? con.u_min[c] : con.rate_min[c];
    const double hi = bounds == Bounds::kBox ? con.u_max[c] : con.rate_max[c];
    const double tol = 1e-6 * (hi - lo);
    for (Eigen::Index i = 0; i < free_inputs; ++i) {
      double v = u[i * m + c];
      if (bounds == Bounds::kRate) {
        if (i + 1 >= free_inputs) continue;
        v = u[(i + 1) * m + c] - v;
      }
      ++total;
      if (v <= lo + tol || v >= hi - tol) ++active;
    }
  }
  return total > 0 ? static_cast<double>(active) / static_cast<double>(total) : 0.0;
}

// Everything a case needs besides the law: the lifted model, the first
// trial's data (u0 = 0, e0 = r) and the constraints.
struct Problem {
  Case c;
  LiftedSystem system;
  Eigen::VectorXd u0, e0;
  NormOptimalConstraints constraints;

  Problem(const Case& case_, Bounds bounds)
      : c(case_), system(Lift(case_, ModelFor(case_))) {
    e0 = Reference(c.N, c.m);
    u0 = Eigen::VectorXd::Zero(c.N * c.m);
    if (bounds != Bounds::kNone) {
      NormOptimalIlc riccati(OptionsFor(NormOptimalBackend::kRiccati));
      riccati.Setup(system, Weights(c.m));
      Eigen::VectorXd u1;
      riccati.Update(u0, e0, &u1);
      constraints = MakeConstraints(bounds, u1, c.m, c.N - system.shift());
    }
  }
};

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// ------------------------------------------------------------------ cache

// A Trial benchmark reuses the law of the Setup benchmark of the same case
// that ran just before it (the expensive setups run once, not twice). Only
// one law is kept; a benchmark of another case drops it first, so the heap
// baselines of later cases do not grow.
struct CachedLaw {
  std::string key;
  std::unique_ptr<Problem> problem;
  std::unique_ptr<NormOptimalIlc> ilc;
};
CachedLaw& Cache() {
  static CachedLaw cache;
  return cache;
}

std::string KeyOf(const Case& c, NormOptimalBackend backend, Bounds bounds) {
  std::ostringstream os;
  os << ToString(backend) << '/' << ToString(bounds) << '/' << c.N << '/' << c.n << '/' << c.m
     << '/' << c.ltv;
  return os.str();
}

// The problem and the law set up for it: from the cache if it holds this
// case, else built here (outside any timing).
CachedLaw TakeLaw(const Case& c, NormOptimalBackend backend, Bounds bounds) {
  CachedLaw law = std::move(Cache());
  Cache() = CachedLaw{};
  if (law.key == KeyOf(c, backend, bounds) && law.ilc) return law;
  law = CachedLaw{};  // free the other case's law before building this one
  law.key = KeyOf(c, backend, bounds);
  law.problem = std::make_unique<Problem>(c, bounds);
  law.ilc = std::make_unique<NormOptimalIlc>(OptionsFor(backend));
  law.ilc->Setup(law.problem->system, Weights(c.m), law.problem->constraints);
  return law;
}

double ProcessCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// --------------------------------------------------------------- benchmarks

// Setup alone (factorisation, Riccati sweep, Ipopt structure); manual
// (wall) time so that building the problem and tearing down the previous
// setup are not counted. cpu_s is the process CPU time of one Setup.
void BM_Setup(benchmark::State& state, NormOptimalBackend backend, Bounds bounds) {
  const Case c = CaseOf(state);
  Cache() = CachedLaw{};  // free the previous case's law first
  auto problem = std::make_unique<Problem>(c, bounds);
  const NormOptimalWeights weights = Weights(c.m);
  double peak = 0.0, cpu = 0.0, retained = 0.0;
  ilc::design::NormOptimalSetupSummary summary;
  std::unique_ptr<NormOptimalIlc> ilc;
  for (auto _ : state) {
    ilc.reset();
    ilc = std::make_unique<NormOptimalIlc>(OptionsFor(backend));
    const ilc::bench::HeapScope heap;
    const double cpu_start = ProcessCpuSeconds();
    const auto start = std::chrono::steady_clock::now();
    summary = ilc->Setup(problem->system, weights, problem->constraints);
    state.SetIterationTime(Seconds(start));
    cpu += ProcessCpuSeconds() - cpu_start;
    peak = std::max(peak, heap.peak_bytes());
    retained = heap.retained_bytes();
  }
  SizeCounters(state, c);
  MemoryCounters(state, c, peak);
  if (ilc::bench::HeapCounting()) {
    state.counters["bytes_retained"] =
        benchmark::Counter(retained, benchmark::Counter::kDefaults, benchmark::Counter::kIs1024);
  }
  state.counters["cpu_s"] =
      cpu / static_cast<double>(std::max<benchmark::IterationCount>(1, state.iterations()));
  if (summary.factor_nonzeros > 0) {
    state.counters["factor_nnz"] = static_cast<double>(summary.factor_nonzeros);
  }
  if (backend == NormOptimalBackend::kRiccati) {
    state.counters["riccati_stages"] = static_cast<double>(summary.riccati_stages);
  }
  Cache() = CachedLaw{KeyOf(c, backend, bounds), std::move(problem), std::move(ilc)};
}

// One unconstrained trial update u1 = u0 + du from (u0, e0) on a law set up
// before the loop.
void BM_Trial(benchmark::State& state, NormOptimalBackend backend) {
  const Case c = CaseOf(state);
  CachedLaw law = TakeLaw(c, backend, Bounds::kNone);
  const Problem& problem = *law.problem;
  NormOptimalIlc& ilc = *law.ilc;
  Eigen::VectorXd u1(c.N * c.m);
  NormOptimalSummary summary = ilc.Update(problem.u0, problem.e0, &u1);  // warm caches
  const ilc::bench::HeapScope heap;
  for (auto _ : state) {
    summary = ilc.Update(problem.u0, problem.e0, &u1);
    benchmark::DoNotOptimize(u1.data());
  }
  const double allocations = heap.allocations();
  const double peak = heap.peak_bytes();
  if (!summary.IsSolved()) state.SkipWithError(summary.BriefReport().c_str());
  SizeCounters(state, c);
  MemoryCounters(state, c, peak);
  if (ilc::bench::HeapCounting()) {
    state.counters["allocs_per_trial"] =
        allocations / static_cast<double>(std::max<benchmark::IterationCount>(1, state.iterations()));
  }
  state.counters["grad_residual"] = GradientResidual(problem.system, problem.u0, problem.e0, u1);
  if (summary.iterations > 0) state.counters["refinements"] = summary.iterations;
}

// Constrained trials with Ipopt or the interior-point method. Cold: every
// iteration is a first trial (no warm start). Warm: a running learning loop
// on a plant whose input gain is 10 % off the model; each iteration is the
// next trial, warm started from the previous one (the plant's response is
// not timed).
void BM_ConstrainedTrial(benchmark::State& state, NormOptimalBackend backend, Bounds bounds,
                         bool warm) {
  const Case c = CaseOf(state);
  CachedLaw law = TakeLaw(c, backend, bounds);
  const Problem& problem = *law.problem;
  NormOptimalIlc& ilc = *law.ilc;
  ilc.ResetWarmStart();
  const Model model = ModelFor(c);
  const LiftedSystem plant = c.ltv ? problem.system : LiftedSystem(LtiModel(model, 1.1), c.N);
  Eigen::VectorXd u = problem.u0, e = problem.e0, u_next(c.N * c.m), y;
  NormOptimalSummary summary;
  if (warm) {
    summary = ilc.Update(u, e, &u_next);  // trial 0, cold
    u = u_next;
    plant.Apply(u, &y);
    e = problem.e0 - y;
  }
  double iterations = 0.0, active = 0.0, peak = 0.0;
  bool failed = false;
  for (auto _ : state) {
    if (!warm) ilc.ResetWarmStart();
    const ilc::bench::HeapScope heap;
    summary = ilc.Update(u, e, &u_next);
    peak = std::max(peak, heap.peak_bytes());
    state.PauseTiming();
    failed = failed || !summary.IsSolved();
    iterations += summary.iterations;
    active = ActiveFraction(bounds, problem.constraints, u_next, c.m, c.N - problem.system.shift());
    if (warm) {
      u = u_next;
      plant.Apply(u, &y);
      e = problem.e0 - y;
    }
    state.ResumeTiming();
  }
  if (failed) state.SkipWithError(summary.BriefReport().c_str());
  SizeCounters(state, c);
  MemoryCounters(state, c, peak);
  state.counters[backend == NormOptimalBackend::kIpopt ? "ipopt_iterations" : "iterations"] =
      iterations / static_cast<double>(std::max<benchmark::IterationCount>(1, state.iterations()));
  state.counters["active_fraction"] = active;
  if (!warm) Cache() = std::move(law);  // for the warm-started benchmark of this case
}


// ------------------------------------------------------ naive reference

// The reference the LTV Riccati law is measured against: a naive
// fixed-size Eigen sweep of the same size, written as the textbook
// recursion (Q = I, S = kSWeight I, R = 0, D = 0 as in every model here):
// setup copies the model into fixed-size matrices and runs
//   H = S + B^T P B,  K = H^{-1} B^T P A,  P <- C^T C + A^T P (A - B K),
// storing K and H^{-1} B^T per stage; a trial runs
//   p_k = C^T e_k + (A - B K)^T p_{k+1},  kff_k = H^{-1} B^T p_{k+1}
// backward and v = kff - K x, x <- A x + B v forward. Its trial's du is
// compared with the Riccati law's (counter max_du_difference).
template <int n, int m>
class NaiveLtvSweep {
 public:
  using MatNN = Eigen::Matrix<double, n, n>;
  using MatNM = Eigen::Matrix<double, n, m>;
  using MatMN = Eigen::Matrix<double, m, n>;
  using MatMM = Eigen::Matrix<double, m, m>;
  using VecN = Eigen::Matrix<double, n, 1>;
  using VecM = Eigen::Matrix<double, m, 1>;

  void Setup(const LiftedSystem& sys) {
    N_ = sys.samples();
    s_ = sys.shift();
    last_input_ = N_ - sys.relative_degree();  // inputs at k < last_input_ (d = 0)
    const auto count = static_cast<std::size_t>(N_);
    A_.resize(count);
    B_.resize(count);
    C_.resize(count);
    K_.resize(count);
    HBt_.resize(count);
    for (Eigen::Index k = 0; k < N_; ++k) {
      const auto i = static_cast<std::size_t>(k);
      A_[i] = sys.A(k);
      B_[i] = sys.B(k);
      C_[i] = sys.C(k);
    }
    MatNN P = MatNN::Zero();
    for (Eigen::Index k = N_ - 1; k >= 0; --k) {
      const auto i = static_cast<std::size_t>(k);
      MatNN Pn = MatNN::Zero();
      if (k >= s_) Pn.noalias() = C_[i].transpose() * C_[i];
      if (k < last_input_) {
        const MatNM PB = P * B_[i];
        const MatMM H = MatMM::Identity() * kSWeight + B_[i].transpose() * PB;
        const Eigen::LLT<MatMM> llt(H);
        K_[i] = llt.solve(PB.transpose() * A_[i]);
        HBt_[i] = llt.solve(B_[i].transpose());
        const MatNN Acl = A_[i] - B_[i] * K_[i];
        Pn.noalias() += A_[i].transpose() * (P * Acl);
      } else {
        Pn.noalias() += A_[i].transpose() * P * A_[i];
      }
      P = 0.5 * (Pn + Pn.transpose());
    }
    kff_.resize(count);
  }

  void Trial(const Eigen::VectorXd& e, Eigen::VectorXd* du) {
    VecN p = VecN::Zero(), pn;
    for (Eigen::Index k = N_ - 1; k >= 0; --k) {
      const auto i = static_cast<std::size_t>(k);
      pn.noalias() = A_[i].transpose() * p;
      if (k < last_input_) {
        const VecM Btp = B_[i].transpose() * p;
        kff_[i].noalias() = HBt_[i] * p;
        pn.noalias() -= K_[i].transpose() * Btp;
      }
      if (k >= s_) pn.noalias() += C_[i].transpose() * e.template segment<m>(k * m);
      p = pn;
    }
    VecN x = VecN::Zero();
    for (Eigen::Index k = 0; k < last_input_; ++k) {
      const auto i = static_cast<std::size_t>(k);
      const VecM v = kff_[i] - K_[i] * x;
      du->template segment<m>(k * m) = v;
      x = A_[i] * x + B_[i] * v;
    }
  }

 private:
  template <class T>
  using Vector = std::vector<T, Eigen::aligned_allocator<T>>;
  Eigen::Index N_ = 0, s_ = 0, last_input_ = 0;
  Vector<MatNN> A_;
  Vector<MatNM> B_;
  Vector<MatMN> C_, K_, HBt_;
  Vector<VecM> kff_;
};

using NaiveSweep = NaiveLtvSweep<20, 2>;

// Setup and trial of the naive sweep on the LTV (20, 2) case; the trial's
// du against the Riccati law's.
void BM_NaiveSetup(benchmark::State& state) {
  const Case c = CaseOf(state);
  Cache() = CachedLaw{};
  const Problem problem(c, Bounds::kNone);
  double cpu = 0.0;
  for (auto _ : state) {
    auto sweep = std::make_unique<NaiveSweep>();
    const double cpu_start = ProcessCpuSeconds();
    const auto start = std::chrono::steady_clock::now();
    sweep->Setup(problem.system);
    state.SetIterationTime(Seconds(start));
    cpu += ProcessCpuSeconds() - cpu_start;
    benchmark::DoNotOptimize(sweep.get());
  }
  SizeCounters(state, c);
  state.counters["cpu_s"] =
      cpu / static_cast<double>(std::max<benchmark::IterationCount>(1, state.iterations()));
}

void BM_NaiveTrial(benchmark::State& state) {
  const Case c = CaseOf(state);
  Cache() = CachedLaw{};
  const Problem problem(c, Bounds::kNone);
  NaiveSweep sweep;
  sweep.Setup(problem.system);
  const Eigen::Index free = (c.N - problem.system.shift()) * c.m;
  Eigen::VectorXd du = Eigen::VectorXd::Zero(c.N * c.m);
  sweep.Trial(problem.e0, &du);
  const ilc::bench::HeapScope heap;
  for (auto _ : state) {
    sweep.Trial(problem.e0, &du);
    benchmark::DoNotOptimize(du.data());
  }
  if (ilc::bench::HeapCounting()) {
    state.counters["allocs_per_trial"] =
        heap.allocations() /
        static_cast<double>(std::max<benchmark::IterationCount>(1, state.iterations()));
  }
  NormOptimalIlc riccati(OptionsFor(NormOptimalBackend::kRiccati));
  riccati.Setup(problem.system, Weights(c.m));
  Eigen::VectorXd u1;
  riccati.Update(problem.u0, problem.e0, &u1);
  SizeCounters(state, c);
  state.counters["max_du_difference"] =
      (u1.head(free) - du.head(free)).cwiseAbs().maxCoeff() / u1.head(free).cwiseAbs().maxCoeff();
}

// ------------------------------------------------------ bandwidth reference

// What the machine reads from memory: the sum of a buffer of doubles
// (bytes given), eight independent accumulators so that the loop waits on
// memory, not on the adds. At 64 MB (larger than any cache here) this is
// the read bandwidth the LTV trial's sweeps compete for; the counter
// bytes_per_second (Google Benchmark's SetBytesProcessed) is the measure,
// and bytes / bytes_per_second the time of one pass. Smaller sizes show
// the caches.
void BM_StreamRead(benchmark::State& state) {
  const auto bytes = static_cast<std::size_t>(state.range(0));
  const std::size_t count = bytes / sizeof(double);
  std::vector<double> buffer(count);
  for (std::size_t i = 0; i < count; ++i) buffer[i] = 1.0 + 1e-9 * static_cast<double>(i % 1000);
  double total = 0.0;
  for (auto _ : state) {
    double a[8] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    const double* x = buffer.data();
    for (std::size_t i = 0; i + 8 <= count; i += 8) {
      for (int j = 0; j < 8; ++j) a[j] += x[i + static_cast<std::size_t>(j)];
    }
    total = ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]));
    benchmark::DoNotOptimize(total);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(bytes));
  state.counters["bytes"] = static_cast<double>(bytes);
  state.counters["sum_error"] = std::abs(total - static_cast<double>(count)) / static_cast<double>(count);
}

// ------------------------------------------------------------------ grids

// The cross through (n, m) = (20, 2): n in {4, 20, 40} at m = 2 and m in
// {1, 6} at n = 20, for N in {1e3, 1e4}, LTI and LTV. At N = 1e5 Riccati
// runs the whole cross; CHOLMOD only n = 4 and (20, 2) LTI, because its
// setup peaks near 80 kB per sample at n = 20 and 290 kB at n = 40 (8 and
// 29 GB at N = 1e5; see README).
std::vector<Case> UnconstrainedCases(NormOptimalBackend backend) {
  std::vector<Case> cases;
  for (const bool ltv : {false, true}) {
    for (const Eigen::Index N : {1'000, 10'000, 100'000}) {
      const bool all = N < 100'000 || backend == NormOptimalBackend::kRiccati;
      for (const Eigen::Index n : {4, 20, 40}) {
        if (all || n == 4 || (n == 20 && !ltv)) cases.push_back({N, n, 2, ltv});
      }
      if (!all) continue;
      for (const Eigen::Index m : {1, 6}) cases.push_back({N, 20, m, ltv});
    }
  }
  return cases;
}

// Dense lifted matrices while N m <= 8000: N up to 4000 at (20, 2), the
// (n, m) cross at N = 1000, and LTV (20, 2) at N = 1000.
std::vector<Case> DenseCases() {
  std::vector<Case> cases;
  for (const Eigen::Index N : {500, 1'000, 2'000, 4'000}) cases.push_back({N, 20, 2, false});
  for (const Eigen::Index n : {4, 40}) cases.push_back({1'000, n, 2, false});
  for (const Eigen::Index m : {1, 6}) cases.push_back({1'000, 20, m, false});
  cases.push_back({1'000, 20, 2, true});
  return cases;
}

// Ipopt: the (n, m) cross and LTV (20, 2) at N = 1e3, (20, 2) LTI at
// N = 1e4. N = 1e5 is left out: about a minute of CPU per cold trial
// (0.3-0.5 s per Ipopt iteration at N = 1e4, linear in N; see README).
std::vector<Case> IpoptCases() {
  std::vector<Case> cases;
  for (const Eigen::Index n : {4, 20, 40}) cases.push_back({1'000, n, 2, false});
  for (const Eigen::Index m : {1, 6}) cases.push_back({1'000, 20, m, false});
  cases.push_back({1'000, 20, 2, true});
  cases.push_back({10'000, 20, 2, false});
  return cases;
}

// The interior-point method: (20, 2) LTI at N = 1e3, 1e4, 1e5 and LTV at
// N = 1e3, 1e4, next to Ipopt's cases of the same size.
std::vector<Case> InteriorPointCases() {
  std::vector<Case> cases;
  for (const Eigen::Index N : {1'000, 10'000, 100'000}) cases.push_back({N, 20, 2, false});
  for (const Eigen::Index N : {1'000, 10'000}) cases.push_back({N, 20, 2, true});
  return cases;
}

bool WarmCase(const Case& c) { return c.n == 20 && c.m == 2 && !c.ltv; }

benchmark::internal::Benchmark* WithArgs(benchmark::internal::Benchmark* b, const Case& c) {
  return b->Args({c.N, c.n, c.m, c.ltv ? 1 : 0})
      ->ArgNames({"N", "n", "m", "ltv"})
      ->Unit(benchmark::kMillisecond);
}

// Each case registers its Setup right before its Trial (see CachedLaw).
void RegisterAll() {
  using B = NormOptimalBackend;
  for (const B backend : {B::kRiccati, B::kCholmod, B::kDenseReference}) {
    const std::string name = ToString(backend);
    for (const Case& c : backend == B::kDenseReference ? DenseCases() : UnconstrainedCases(backend)) {
      WithArgs(benchmark::RegisterBenchmark(("NormOptimal/Setup/" + name).c_str(), BM_Setup,
                                            backend, Bounds::kNone),
               c)
          ->UseManualTime();
      WithArgs(benchmark::RegisterBenchmark(("NormOptimal/Trial/" + name).c_str(), BM_Trial,
                                            backend),
               c);
    }
  }
  // The read bandwidth the LTV trial's sweeps are bound by: 1 MB and 8 MB
  // (caches), 64 MB (memory, about what the trial reads at N = 1e4).
  for (const std::int64_t bytes : {1 << 20, 8 << 20, 16 << 20, 32 << 20, 64 << 20}) {
    benchmark::RegisterBenchmark("Reference/StreamRead", BM_StreamRead)
        ->Arg(bytes)
        ->ArgName("bytes")
        ->Unit(benchmark::kMillisecond);
  }
  // The naive fixed-size sweep beside the LTV Riccati law of the same size.
  for (const Eigen::Index N : {1'000, 10'000, 100'000}) {
    const Case c{N, 20, 2, true};
    WithArgs(benchmark::RegisterBenchmark("NormOptimal/Setup/naive-sweep", BM_NaiveSetup), c)
        ->UseManualTime();
    WithArgs(benchmark::RegisterBenchmark("NormOptimal/Trial/naive-sweep", BM_NaiveTrial), c);
  }
  for (const B backend : {B::kIpopt, B::kInteriorPoint}) {
    for (const Bounds bounds : {Bounds::kBox, Bounds::kRate}) {
      const std::string name = std::string(ToString(backend)) + "-" + ToString(bounds);
      const bool ipopt = backend == B::kIpopt;
      for (const Case& c : ipopt ? IpoptCases() : InteriorPointCases()) {
        WithArgs(benchmark::RegisterBenchmark(("NormOptimal/Setup/" + name).c_str(), BM_Setup,
                                              backend, bounds),
                 c)
            ->UseManualTime();
        // Ipopt solves take seconds: a fixed count instead of Google
        // Benchmark's adaptive one; the interior-point method likewise at
        // N = 1e5.
        const int cold = ipopt ? (c.N > 1'000 ? 1 : 2) : (c.N > 10'000 ? 2 : 5);
        WithArgs(benchmark::RegisterBenchmark(("NormOptimal/Trial/" + name).c_str(),
                                              BM_ConstrainedTrial, backend, bounds, false),
                 c)
            ->Iterations(cold);
        if (!WarmCase(c)) continue;
        WithArgs(benchmark::RegisterBenchmark(("NormOptimal/WarmTrial/" + name).c_str(),
                                              BM_ConstrainedTrial, backend, bounds, true),
                 c)
            ->Iterations(ipopt ? (c.N > 1'000 ? 2 : 4) : (c.N > 10'000 ? 3 : 6));
      }
    }
  }
}

// ----------------------------------------------------------------- context

// The BLAS and LAPACK libraries mapped into this process.
std::string LoadedBlas() {
  std::ifstream maps("/proc/self/maps");
  std::set<std::string> found;
  std::string line;
  while (std::getline(maps, line)) {
    const auto slash = line.find('/');
    if (slash == std::string::npos) continue;
    const std::string path = line.substr(slash);
    const std::string file = path.substr(path.rfind('/') + 1);
    if (file.find("blas") != std::string::npos || file.find("lapack") != std::string::npos ||
        file.find("atlas") != std::string::npos || file.find("mkl") != std::string::npos) {
      found.insert(path);
    }
  }
  std::string out;
  for (const std::string& path : found) out += (out.empty() ? "" : ", ") + path;
  return out.empty() ? "none mapped" : out;
}

std::string CpuModel() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(' ', colon + 1));
    }
  }
  return "unknown";
}

// The library that provides `symbol` to the solvers (the first definition
// in the global lookup order, as the dynamic linker binds it).
std::string Provider(const char* symbol) {
  void* address = dlsym(RTLD_DEFAULT, symbol);
  Dl_info info{};
  if (address == nullptr || dladdr(address, &info) == 0 || info.dli_fname == nullptr) {
    return "not found";
  }
  return info.dli_fname;
}

// BLAS and OpenMP thread counts: one thread each unless OPENBLAS_NUM_THREADS
// or OMP_NUM_THREADS say otherwise (MUMPS inside Ipopt and CHOLMOD use
// OpenMP). Then the libraries in the context: which are mapped, which one
// provides dgemm_ (level-3 BLAS of CHOLMOD and MUMPS) and dpotrf_ (LAPACK),
// OpenBLAS's configuration.
void AddBlasContext() {
  using GetConfig = char* (*)();
  using GetThreads = int (*)();
  using SetThreads = void (*)(int);
  const auto get_config = reinterpret_cast<GetConfig>(dlsym(RTLD_DEFAULT, "openblas_get_config"));
  const auto get_threads =
      reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  const auto set_threads =
      reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  const auto omp_get = reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "omp_get_max_threads"));
  const auto omp_set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "omp_set_num_threads"));
  if (std::getenv("OPENBLAS_NUM_THREADS") == nullptr && set_threads != nullptr) set_threads(1);
  if (std::getenv("OMP_NUM_THREADS") == nullptr && omp_set != nullptr) omp_set(1);
  benchmark::AddCustomContext("blas_mapped", LoadedBlas());
  benchmark::AddCustomContext("blas_dgemm_from", Provider("dgemm_"));
  benchmark::AddCustomContext("lapack_dpotrf_from", Provider("dpotrf_"));
  if (get_config != nullptr) benchmark::AddCustomContext("blas_config", get_config());
  if (get_threads != nullptr) {
    benchmark::AddCustomContext("blas_threads", std::to_string(get_threads()));
  }
  if (omp_get != nullptr) benchmark::AddCustomContext("omp_threads", std::to_string(omp_get()));
}

// ------------------------------------------------------------------- plot

// Time per sample against N from a results file, for (n, m) = (20, 2):
// one panel for setup, one for a trial; LTV cases dashed in the legend as
// "(LTV)". Rendered with ilc::RenderFigure (gnuplot).
int PlotResults(const std::string& from, const std::string& to) {
  std::ifstream in(from);
  if (!in) {
    std::cerr << "lifted_benchmark: cannot read " << from << "\n";
    return 1;
  }
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    std::cerr << "lifted_benchmark: " << from << " is not benchmark JSON: " << e.what() << "\n";
    return 1;
  }
  const std::regex name(
      R"(NormOptimal/(\w+)/([\w-]+)/N:(\d+)/n:20/m:2/ltv:(\d))");
  // (panel, series label) -> N -> microseconds per sample.
  std::map<std::pair<std::string, std::string>, std::map<double, double>> series;
  const std::map<std::string, double> unit = {{"ns", 1e-9}, {"us", 1e-6}, {"ms", 1e-3}, {"s", 1.0}};
  for (const auto& b : json.at("benchmarks")) {
    std::smatch match;
    const std::string run = b.at("name").get<std::string>();
    if (b.value("run_type", "iteration") != "iteration" || b.value("error_occurred", false) ||
        !std::regex_search(run, match, name)) {
      continue;
    }
    const std::string kind = match[1];
    const std::string panel = kind == "Setup" ? "setup" : kind == "Trial" ? "trial (cold for Ipopt)"
                                                                           : "";
    if (panel.empty()) continue;
    const double N = std::stod(match[3]);
    const std::string label = std::string(match[2]) + (match[4] == "1" ? " (LTV)" : "");
    const double seconds = b.at("real_time").get<double>() * unit.at(b.at("time_unit"));
    series[{panel, label}][N] = seconds / N * 1e6;
  }
  ilc::Figure figure;
  figure.title = "Norm-optimal ILC, n = 20 states, m = 2 channels: time per sample";
  figure.columns = 2;
  figure.width_px = 1400;
  figure.height_px = 600;
  for (const std::string panel_name : {"setup", "trial (cold for Ipopt)"}) {
    ilc::PlotPanel& panel = figure.AddPanel(
        panel_name, {"trial length N", "samples", true, {}, {}},
        {"time per sample", "us", true, {}, {}});
    panel.legend = "outside right";
    for (const auto& [key, points] : series) {
      if (key.first != panel_name) continue;
      Eigen::VectorXd x(static_cast<Eigen::Index>(points.size())), y(x.size());
      Eigen::Index i = 0;
      for (const auto& [N, t] : points) {
        x[i] = N;
        y[i++] = t;
      }
      panel.AddLine(key.second, x, y).style = ilc::SeriesStyle::kLinesPoints;
    }
  }
  if (figure.panels[0].series.empty() || figure.panels[1].series.empty()) {
    std::cerr << "lifted_benchmark: " << from << " has no n = 20, m = 2 cases to plot\n";
    return 1;
  }
  const ilc::PlotSummary summary = ilc::RenderFigure(figure, to);
  std::cout << summary.BriefReport() << "\n";
  return summary.ok() ? 0 : 1;
}

// The CPUs this process may run on ("0-1", "1"), e.g. when pinned with
// taskset: on the test machine one of the two virtual CPUs runs the same
// code about 1.4 times slower than the other.
std::string CpuAffinity() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) != 0) return "unknown";
  std::string cpus;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (!CPU_ISSET(cpu, &set)) continue;
    int last = cpu;
    while (last + 1 < CPU_SETSIZE && CPU_ISSET(last + 1, &set)) ++last;
    if (!cpus.empty()) cpus += ",";
    cpus += last > cpu ? std::to_string(cpu) + "-" + std::to_string(last) : std::to_string(cpu);
    cpu = last;
  }
  return cpus;
}

}  // namespace

// lifted_benchmark [Google Benchmark flags]
// lifted_benchmark --plot RESULTS.json IMAGE.png   (time per sample against N)
int main(int argc, char** argv) {
  if (argc == 4 && std::string(argv[1]) == "--plot") return PlotResults(argv[2], argv[3]);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  AddBlasContext();
  benchmark::AddCustomContext("cpu_model", CpuModel());
  benchmark::AddCustomContext("cpu_affinity", CpuAffinity());
#if defined(__GNUC__) && defined(__x86_64__)
  benchmark::AddCustomContext(
      "cpu_avx2_fma",
      __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? "yes" : "no");
#endif
  benchmark::AddCustomContext("eigen", std::to_string(EIGEN_WORLD_VERSION) + "." +
                                           std::to_string(EIGEN_MAJOR_VERSION) + "." +
                                           std::to_string(EIGEN_MINOR_VERSION));
  benchmark::AddCustomContext("heap_counting",
                              ilc::bench::HeapCounting() ? "malloc counter (memory.h)" : "off");
  RegisterAll();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
