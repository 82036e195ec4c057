#include "ilc/studies/lti_sandbox.h"

#include <Eigen/SparseCore>
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "design_config.h"
#include "ilc/core/errors.h"
#include "ilc/io/log.h"
#include "ilc/io/output_folder.h"
#include "ilc/plot/plot.h"
#include "ilc/design/convergence.h"
#include "ilc/design/learning_law.h"
#include "ilc/design/lifted.h"
#include "ilc/studies/trial_loop.h"

namespace ilc::studies {

using namespace ::ilc::design;
namespace {

namespace fs = std::filesystem;

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

bool Fail(std::string* why, const std::string& message) {
  if (why != nullptr) *why = message;
  return false;
}

std::string Size(const Eigen::MatrixXd& m) { return internal::Concat(m.rows(), "x", m.cols()); }

// --- Parsing -----------------------------------------------------------------

StateSpace ParseStateSpace(const ConfigNode& node) {
  node.RequireOnlyKeys({"A", "B", "C", "D", "Ts", "continuous"});
  StateSpace sys;
  sys.A = node.Get<Eigen::MatrixXd>("A");
  sys.B = node.Get<Eigen::MatrixXd>("B");
  sys.C = node.Get<Eigen::MatrixXd>("C");
  const Eigen::Index n = sys.A.rows();
  if (n == 0 || sys.A.cols() != n) {
    throw node["A"].Error("A is " + Size(sys.A) + ", expected a square matrix with at least 1 row");
  }
  if (sys.B.rows() != n || sys.B.cols() == 0) {
    throw node["B"].Error(internal::Concat("B is ", Size(sys.B), " but A is ", Size(sys.A),
                                           ", expected B with ", n, " rows (n x m)"));
  }
  if (sys.C.cols() != n || sys.C.rows() == 0) {
    throw node["C"].Error(internal::Concat("C is ", Size(sys.C), " but A is ", Size(sys.A),
                                           ", expected C with ", n, " columns (p x n)"));
  }
  const Eigen::Index m = sys.B.cols(), p = sys.C.rows();
  if (node.Has("D")) {
    sys.D = node.Get<Eigen::MatrixXd>("D");
    if (sys.D.rows() != p || sys.D.cols() != m) {
      throw node["D"].Error(internal::Concat("D is ", Size(sys.D), ", expected ", p, "x", m,
                                             " (outputs of C x inputs of B)"));
    }
  } else {
    sys.D = Eigen::MatrixXd::Zero(p, m);
  }
  const double ts = node.GetPositive<double>("Ts");
  if (!std::isfinite(ts)) throw node["Ts"].Error("must be finite");
  // Entries of 1e300 are finite, but products of two overflow: at most
  // 1e150 in magnitude.
  for (const char* key : {"A", "B", "C", "D"}) {
    if (!node.Has(key)) continue;
    const Eigen::MatrixXd& m = *key == 'A' ? sys.A : *key == 'B' ? sys.B : *key == 'C' ? sys.C : sys.D;
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      for (Eigen::Index j = 0; j < m.cols(); ++j) {
        if (!(std::abs(m(i, j)) <= 1e150)) {
          throw node[key].Error(internal::Concat(key, "(", i, ", ", j, ") = ", m(i, j),
                                                 ": entries must be finite and at most 1e150 "
                                                 "in magnitude"));
        }
      }
    }
  }
  if (node.Get("continuous", false)) {
    sys.sample_time = 0.0;
    sys = Discretize(sys, ts);
    if (!sys.A.allFinite() || !sys.B.allFinite()) {
      throw node.Error("the continuous model overflows when discretized at Ts; rescale it");
    }
  } else {
    sys.sample_time = ts;
  }
  return sys;
}

// A c x c (or rows x cols) weight: a number (times the identity, square
// only), a list (the diagonal, square only) or a matrix.
Eigen::MatrixXd ParseGainMatrix(const ConfigNode& node, Eigen::Index rows, Eigen::Index cols,
                                const std::string& what) {
  if (node.IsScalar()) {
    const double value = node.As<double>();
    if (rows != cols) {
      throw node.Error(internal::Concat("a number means a multiple of the identity, but ", what,
                                        " is ", rows, "x", cols, "; give a matrix"));
    }
    return value * Eigen::MatrixXd::Identity(rows, cols);
  }
  if (node.IsSequence() && node.size() > 0 && node.Element(0).IsScalar()) {
    const Eigen::VectorXd d = node.As<Eigen::VectorXd>();
    if (rows != cols || d.size() != rows) {
      throw node.Error(internal::Concat("a list is the diagonal of ", what, " (", rows, "x", cols,
                                        "), expected ", rows, " entries, got ", d.size()));
    }
    return d.asDiagonal();
  }
  const Eigen::MatrixXd matrix = node.As<Eigen::MatrixXd>();
  if (matrix.rows() != rows || matrix.cols() != cols) {
    throw node.Error(
        internal::Concat("is ", Size(matrix), ", expected ", rows, "x", cols, " (", what, ")"));
  }
  if (!matrix.allFinite()) throw node.Error("must be finite");
  return matrix;
}

Eigen::MatrixXd ParseWeight(const ConfigNode& node, Eigen::Index size, const std::string& what) {
  const Eigen::MatrixXd w = ParseGainMatrix(node, size, size, what);
  std::string why;
  if (!Weight::Block(w).IsValid(size, 1, &why)) throw node.Error(why);
  return w;
}

// A bound: a number for every channel or one entry per channel.
Eigen::VectorXd ParseBound(const ConfigNode& node, Eigen::Index channels, const std::string& what) {
  if (node.IsScalar()) return Eigen::VectorXd::Constant(channels, node.As<double>());
  const Eigen::VectorXd v = node.As<Eigen::VectorXd>();
  if (v.size() != channels) {
    throw node.Error(internal::Concat("has ", v.size(), " entries, expected ", channels, " (", what,
                                      ") or one number for all"));
  }
  return v;
}

std::vector<Eigen::Index> ParseIndices(const ConfigNode& node, Eigen::Index inputs) {
  std::vector<Eigen::Index> out;
  const std::vector<ConfigNode> elements = node.Elements();
  for (std::size_t i = 0; i < elements.size(); ++i) {
    const int index = elements[i].As<int>();
    if (index < 0 || index >= inputs) {
      throw elements[i].Error(internal::Concat("input index ", index,
                                               " is out of range: the plant has ", inputs,
                                               " inputs, expected 0..", inputs - 1));
    }
    if (std::find(out.begin(), out.end(), index) != out.end()) {
      throw elements[i].Error(internal::Concat("input index ", index, " is given twice"));
    }
    out.push_back(index);
  }
  return out;
}

SandboxLaw ParseLaw(const ConfigNode& node, const StateSpace& model,
                    const std::vector<Eigen::Index>& correction_inputs) {
  SandboxLaw law;
  const std::string type = node.GetChoice(
      "type", {"norm-optimal", "constrained-norm-optimal", "plant-inverse", "gradient", "pd"});
  const Eigen::Index p = model.outputs();
  const Eigen::Index c = static_cast<Eigen::Index>(correction_inputs.size());
  if (type == "norm-optimal" || type == "constrained-norm-optimal") {
    const bool constrained = type == "constrained-norm-optimal";
    law.kind = constrained ? SandboxLawKind::kConstrainedNormOptimal : SandboxLawKind::kNormOptimal;
    if (constrained) {
      node.RequireOnlyKeys({"type", "Q", "R", "S", "u_min", "u_max", "rate_min", "rate_max",
                            "y_min", "y_max", "backend", "solver"});
      law.solver.backend = node.Has("backend")
                               ? *FromName(kNormOptimalBackendNames,
                                           node["backend"].AsChoice({"ipm", "ipopt"}))
                               : NormOptimalBackend::kInteriorPoint;
      auto& b = law.constraints;
      if (node.Has("u_min")) b.u_min = ParseBound(node["u_min"], c, "one per correction input");
      if (node.Has("u_max")) b.u_max = ParseBound(node["u_max"], c, "one per correction input");
      if (node.Has("rate_min")) {
        b.rate_min = ParseBound(node["rate_min"], c, "one per correction input");
      }
      if (node.Has("rate_max")) {
        b.rate_max = ParseBound(node["rate_max"], c, "one per correction input");
      }
      if (node.Has("y_min")) b.y_min = ParseBound(node["y_min"], p, "one per output");
      if (node.Has("y_max")) b.y_max = ParseBound(node["y_max"], p, "one per output");
      std::string why;
      if (!b.IsValid(c, p, &why)) throw node.Error(why);
      if (b.empty()) {
        throw node.Error(
            "no bounds given; use u_min/u_max, rate_min/rate_max or y_min/y_max "
            "(or type norm-optimal)");
      }
    } else {
      node.RequireOnlyKeys({"type", "Q", "R", "S", "backend", "solver"});
      law.solver.backend =
          node.GetEnum("backend", kNormOptimalBackendNames, NormOptimalBackend::kRiccati);
    }
    if (node.Has("solver")) ParseSolverOptions(node["solver"], &law.solver);
    law.Q = ParseWeight(node["Q"], p, "Q is p x p, one row per output");
    if (law.Q.isZero(0.0)) throw node["Q"].Error("must not be zero");
    law.R = node.Has("R") ? ParseWeight(node["R"], c, "R is c x c, one row per correction input")
                          : Eigen::MatrixXd::Zero(c, c);
    law.S = node.Has("S") ? ParseWeight(node["S"], c, "S is c x c, one row per correction input")
                          : Eigen::MatrixXd::Zero(c, c);
  } else if (type == "plant-inverse") {
    law.kind = SandboxLawKind::kPlantInverse;
    node.RequireOnlyKeys(
        {"type", "learning_gain", "inversion", "cancellable_zero_radius", "extension", "q_filter",
         "order"});
    if (c != 1 || p != 1) {
      throw node["type"].Error(internal::Concat(
          "plant-inverse needs one correction input and one output (SISO), got ", c,
          " correction inputs and ", p, " outputs; use norm-optimal or gradient"));
    }
    law.gain = node.GetPositive<double>("learning_gain", design::SerialIlcOptions{}.learning_gain);
    law.inversion = ParseInversionOptions(node);
    if (node.Has("q_filter")) law.q_filter = ParseQFilterOptions(node["q_filter"], model.sample_time);
    law.order = node.GetEnum("order", kLearningOrderNames, design::SerialIlcOptions{}.order);
    try {
      PlantInverse::FromStateSpace(CorrectionModel(model, correction_inputs), law.inversion);
    } catch (const std::invalid_argument& e) {
      throw node.Error("cannot invert the design model: " + WithoutApiPrefix(e.what()));
    }
  } else if (type == "gradient") {
    law.kind = SandboxLawKind::kGradient;
    node.RequireOnlyKeys({"type", "step"});
    law.step = node.GetPositive<double>("step");
  } else {
    law.kind = SandboxLawKind::kPd;
    node.RequireOnlyKeys({"type", "kp", "kd", "preview"});
    law.kp = ParseGainMatrix(node["kp"], c, p, "kp is c x p: correction inputs x outputs");
    law.kd = node.Has("kd")
                 ? ParseGainMatrix(node["kd"], c, p, "kd is c x p: correction inputs x outputs")
                 : Eigen::MatrixXd::Zero(c, p);
    law.preview = node.GetInRange<int>("preview", 1, 1000000, 1);
  }
  return law;
}

Eigen::MatrixXd ReadReference(const ConfigNode& node, double sample_time, Eigen::Index outputs,
                              fs::path* file) {
  *file = node.AsPath();
  std::error_code ec;
  if (!fs::is_regular_file(*file, ec)) {
    // A long value (a multi-line plain scalar, say) is echoed in part.
    std::string shown = file->string();
    if (shown.size() > 120) {
      shown = shown.substr(0, 100) + "... (" + std::to_string(shown.size()) + " characters)";
    }
    throw node.Error("the reference " + shown +
                     (fs::exists(*file, ec) ? " is not a regular file" : " does not exist") +
                     "; expected a CSV or .mat log");
  }
  LogReadOptions options;
  options.time_column = "t";
  options.sample_time = sample_time;
  const Log log = ReadLog(*file, options);
  std::vector<std::string> columns;
  for (const std::string& name : log.names()) {
    if (name != log.time_column()) columns.push_back(name);
  }
  if (static_cast<Eigen::Index>(columns.size()) != outputs) {
    std::string list;
    for (const auto& name : columns) list += (list.empty() ? "" : ", ") + name;
    throw node.Error(internal::Concat("the reference ", file->string(), " has ", columns.size(),
                                      " columns besides the time column (", list, "), expected ",
                                      outputs, ": one per plant output"));
  }
  const double h = log.SampleTime();
  if (std::abs(h - sample_time) > 1e-6 * sample_time) {
    throw node.Error(internal::Concat("the reference ", file->string(), " is sampled every ", h,
                                      " s, expected the plant's Ts = ", sample_time, " s"));
  }
  return log.Gather(columns);
}

// --- Running -----------------------------------------------------------------

PdLawOptions PdOptions(const SandboxLaw& law) {
  PdLawOptions options;
  options.kp = law.kp;
  options.kd = law.kd;
  options.preview = law.preview;
  return options;
}

// sigma_max of I - L G_plant restricted to the inputs that change the error.
double LiftedFactor(const LtiSandboxConfig& config, const StateSpace& model_c) {
  const Eigen::Index n = config.samples(), c = config.corrections();
  const LiftedSystem plant(CorrectionModel(config.plant, config.correction_inputs), n);
  LinearOperator l;
  Eigen::Index frozen = plant.shift();
  if (config.law.kind == SandboxLawKind::kGradient) {
    l = Scale(config.law.step, Transpose(LinearOperator::FromLifted(LiftedSystem(model_c, n))));
  } else {
    l = LinearOperator::FromSparse(PdLawMatrix(PdOptions(config.law), n));
    frozen = std::max<Eigen::Index>(frozen, config.law.preview);
  }
  if (frozen >= n) return std::numeric_limits<double>::quiet_NaN();
  const LiftedConvergenceReport report =
      LiftedConvergence(LinearOperator{}, l, {LinearOperator::FromLifted(plant)}, frozen * c);
  return report.estimates.front().IsConverged() ? report.worst
                                                : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

const char* ToString(SandboxLawKind kind) {
  switch (kind) {
    case SandboxLawKind::kNormOptimal:
      return "norm-optimal";
    case SandboxLawKind::kConstrainedNormOptimal:
      return "constrained-norm-optimal";
    case SandboxLawKind::kPlantInverse:
      return "plant-inverse";
    case SandboxLawKind::kGradient:
      return "gradient";
    case SandboxLawKind::kPd:
      return "pd";
  }
  return "?";
}

const char* ToString(LtiSandboxSummary::Termination termination) {
  switch (termination) {
    case LtiSandboxSummary::Termination::kNotRun:
      return "not run";
    case LtiSandboxSummary::Termination::kCompleted:
      return "completed";
    case LtiSandboxSummary::Termination::kLawFailed:
      return "law failed";
    case LtiSandboxSummary::Termination::kDiverged:
      return "diverged";
  }
  return "?";
}

StateSpace CorrectionModel(const StateSpace& model, const std::vector<Eigen::Index>& inputs) {
  StateSpace out = model;
  out.B.resize(model.states(), static_cast<Eigen::Index>(inputs.size()));
  out.D.resize(model.outputs(), static_cast<Eigen::Index>(inputs.size()));
  for (std::size_t l = 0; l < inputs.size(); ++l) {
    const Eigen::Index i = inputs[l];
    ILC_CHECK_ARGUMENT(i >= 0 && i < model.inputs(), "CorrectionModel: input index ", i,
                       " out of range [0, ", model.inputs(), ")");
    out.B.col(static_cast<Eigen::Index>(l)) = model.B.col(i);
    out.D.col(static_cast<Eigen::Index>(l)) = model.D.col(i);
  }
  return out;
}

bool LtiSandboxConfig::IsValid(std::string* why) const {
  std::string reason;
  if (!ilc::IsValid(plant, &reason)) return Fail(why, "plant: " + reason);
  if (!ilc::IsValid(model, &reason)) return Fail(why, "model: " + reason);
  if (!plant.IsDiscrete() || !model.IsDiscrete()) {
    return Fail(why, "plant and model must be discrete (discretize continuous ones first)");
  }
  if (std::abs(plant.sample_time - model.sample_time) > 1e-12 * plant.sample_time) {
    return Fail(why, internal::Concat("model Ts = ", model.sample_time,
                                      " s differs from plant Ts = ", plant.sample_time, " s"));
  }
  if (model.inputs() != plant.inputs() || model.outputs() != plant.outputs()) {
    return Fail(why,
                internal::Concat("model has ", model.inputs(), " inputs and ", model.outputs(),
                                 " outputs, the plant ", plant.inputs(), " and ", plant.outputs()));
  }
  const Eigen::Index p = plant.outputs(), m = plant.inputs(), c = corrections();
  if (reference.rows() < 2 || reference.cols() != p || !reference.allFinite()) {
    return Fail(why, internal::Concat("reference is ", Size(reference), ", expected N x ", p,
                                      " (N >= 2, finite)"));
  }
  if (!reference_inputs.empty() && static_cast<Eigen::Index>(reference_inputs.size()) != p) {
    return Fail(why, internal::Concat("reference_inputs has ", reference_inputs.size(),
                                      " entries, expected ", p, " (one per output) or none"));
  }
  if (c < 1) return Fail(why, "correction_inputs is empty");
  for (const auto* list : {&reference_inputs, &correction_inputs}) {
    std::set<Eigen::Index> seen;
    for (const Eigen::Index i : *list) {
      if (i < 0 || i >= m) {
        return Fail(why, internal::Concat("input index ", i, " out of range [0, ", m, ")"));
      }
      if (!seen.insert(i).second)
        return Fail(why, internal::Concat("input index ", i, " repeated"));
    }
  }
  if (trials < 1) return Fail(why, internal::Concat("trials = ", trials, " must be >= 1"));
  switch (law.kind) {
    case SandboxLawKind::kNormOptimal:
    case SandboxLawKind::kConstrainedNormOptimal: {
      if (law.Q.rows() != p || law.Q.cols() != p) {
        return Fail(why, internal::Concat("law.Q is ", Size(law.Q), ", expected ", p, "x", p));
      }
      for (const auto* w : {&law.R, &law.S}) {
        if (w->size() != 0 && (w->rows() != c || w->cols() != c)) {
          return Fail(why, internal::Concat("law.R/S is ", Size(*w), ", expected ", c, "x", c));
        }
      }
      if (law.kind == SandboxLawKind::kConstrainedNormOptimal &&
          !law.constraints.IsValid(c, p, &reason)) {
        return Fail(why, "law constraints: " + reason);
      }
      if (law.kind == SandboxLawKind::kConstrainedNormOptimal &&
          law.solver.backend != NormOptimalBackend::kInteriorPoint &&
          law.solver.backend != NormOptimalBackend::kIpopt) {
        return Fail(why, internal::Concat("law.backend ", ToString(law.solver.backend),
                                          " cannot solve the constrained law: use ipm or ipopt"));
      }
      if (!law.solver.IsValid(&reason)) return Fail(why, "law.solver: " + reason);
      break;
    }
    case SandboxLawKind::kPlantInverse:
      if (c != 1 || p != 1) return Fail(why, "plant-inverse needs c = p = 1 (SISO)");
      if (!(law.gain > 0.0) || !std::isfinite(law.gain)) return Fail(why, "law.gain must be > 0");
      if (!law.inversion.IsValid(&reason)) return Fail(why, "law.inversion: " + reason);
      if (!law.q_filter.IsValid(&reason)) return Fail(why, "law.q_filter: " + reason);
      break;
    case SandboxLawKind::kGradient:
      if (!(law.step > 0.0) || !std::isfinite(law.step)) return Fail(why, "law.step must be > 0");
      break;
    case SandboxLawKind::kPd:
      if (law.kp.rows() != c || law.kp.cols() != p || law.kd.rows() != c || law.kd.cols() != p) {
        return Fail(why, internal::Concat("law.kp is ", Size(law.kp), " and law.kd ", Size(law.kd),
                                          ", expected ", c, "x", p));
      }
      if (law.preview < 1) return Fail(why, "law.preview must be >= 1");
      break;
  }
  return true;
}

LtiSandboxConfig ParseLtiSandboxConfig(const ConfigNode& root) {
  root.RequireOnlyKeys({"name", "plant", "model", "reference", "reference_inputs",
                        "correction_inputs", "law", "trials"});
  LtiSandboxConfig config;
  config.file = root.file();
  config.name = root.Get("name", "");
  config.plant = ParseStateSpace(root["plant"]);
  if (root.Has("model")) {
    config.model = ParseStateSpace(root["model"]);
    const ConfigNode node = root["model"];
    if (config.model.inputs() != config.plant.inputs() ||
        config.model.outputs() != config.plant.outputs()) {
      throw node.Error(internal::Concat(
          "the model has ", config.model.inputs(), " inputs and ", config.model.outputs(),
          " outputs, expected those of the plant: ", config.plant.inputs(), " and ",
          config.plant.outputs()));
    }
    if (std::abs(config.model.sample_time - config.plant.sample_time) >
        1e-12 * config.plant.sample_time) {
      throw node["Ts"].Error(internal::Concat("the model's Ts = ", config.model.sample_time,
                                              " s differs from the plant's ",
                                              config.plant.sample_time, " s"));
    }
  } else {
    config.model = config.plant;
  }
  const Eigen::Index m = config.plant.inputs(), p = config.plant.outputs();
  config.reference =
      ReadReference(root["reference"], config.plant.sample_time, p, &config.reference_file);
  config.reference_inputs = ParseIndices(root["reference_inputs"], m);
  if (!config.reference_inputs.empty() &&
      static_cast<Eigen::Index>(config.reference_inputs.size()) != p) {
    throw root["reference_inputs"].Error(
        internal::Concat("has ", config.reference_inputs.size(), " entries, expected ", p,
                         " (one plant input per reference column) or [] (the reference drives "
                         "no input)"));
  }
  config.correction_inputs = ParseIndices(root["correction_inputs"], m);
  if (config.correction_inputs.empty()) {
    throw root["correction_inputs"].Error("must name at least one plant input");
  }
  config.trials = root.GetInRange<int>("trials", 1, 1000000);
  config.law = ParseLaw(root["law"], config.model, config.correction_inputs);
  config.law_line = root["law"].location().line;
  config.model_line = root[root.Has("model") ? "model" : "plant"].location().line;
  std::string why;
  if (!config.IsValid(&why)) throw InputError({config.file, 0, ""}, why);
  return config;
}

LtiSandboxConfig LoadLtiSandboxConfig(const std::filesystem::path& path) {
  return ParseLtiSandboxConfig(ConfigNode::LoadFile(path));
}

std::vector<std::string> SandboxWarnings(const LtiSandboxConfig& config) {
  std::vector<std::string> warnings;
  const SandboxLaw& law = config.law;
  if (config.trials == 1) {
    warnings.push_back("trials = 1: only the uncorrected trial runs, the law is never applied");
  }
  if (law.kind == SandboxLawKind::kPd && law.preview >= config.samples()) {
    warnings.push_back(internal::Concat(
        "law.preview = ", law.preview, " samples is not shorter than the trial's ",
        config.samples(), " samples: the PD law changes no input"));
  }
  if (law.kind == SandboxLawKind::kPlantInverse && law.gain >= 2.0) {
    warnings.push_back(internal::Concat(
        "law.learning_gain = ", law.gain,
        " >= 2: |1 - g| >= 1, so the error does not shrink even with an exact model "
        "(0 < g < 2 converges, g = 1 in one trial)"));
  }
  return warnings;
}

namespace {

InputError LawSetupError(const LtiSandboxConfig& config, const std::string& what) {
  const SandboxLaw& law = config.law;
  const bool norm_optimal =
      law.kind == SandboxLawKind::kNormOptimal || law.kind == SandboxLawKind::kConstrainedNormOptimal;
  if (what.find("depends on the") != std::string::npos &&
      what.find("Markov parameters vanish") != std::string::npos) {
    return InputError({config.file, config.model_line, ""},
                      internal::Concat("no output of the ", config.samples(),
                                       "-sample trial depends on the correction inputs (all "
                                       "Markov parameters C A^k B, D vanish within the trial): "
                                       "check B, C, D and correction_inputs"));
  }
  if (norm_optimal && what.find("singular") != std::string::npos) {
    const bool unweighted = law.R.isZero(0.0) && law.S.isZero(0.0);
    const bool no_feedthrough = config.model.D.isZero(0.0);
    std::string text =
        unweighted ? std::string("law.R and law.S are 0") +
                         (no_feedthrough ? " and the plant has no feedthrough (D = 0)" : "") +
                         ": G^T Q G is singular on this plant (an input changes no weighted error, "
                         "or nearly none); set law.S or law.R > 0, e.g. S: 1e-6"
                   : "G^T Q G + S + R is singular on this plant (an input changes no weighted "
                     "error, or nearly none); increase law.S or law.R";
    return InputError({config.file, config.law_line, unweighted ? "law.R" : "law"}, text);
  }
  return InputError({config.file, config.law_line, "law"},
                    "cannot set up the " + std::string(ToString(law.kind)) +
                        " law on the model: " + WithoutApiPrefix(what));
}

bool AllFinite(const Eigen::MatrixXd& m) { return m.allFinite(); }

// Where trial `trial` (input u, N x c; error e, N x p) diverged: the first
// non-finite value in time order (the input before the error at a sample),
// else the largest |e|.
LtiSandboxSummary::Divergence LocateDivergence(const LtiSandboxConfig& config, int trial,
                                               const Eigen::MatrixXd& u, const Eigen::MatrixXd& e) {
  LtiSandboxSummary::Divergence d;
  d.trial = trial;
  const auto at = [&](Eigen::Index k, std::string signal, double value, bool non_finite) {
    d.sample = k;
    d.time_s = static_cast<double>(k) * config.sample_time();
    d.signal = std::move(signal);
    d.value = value;
    d.non_finite = non_finite;
  };
  for (Eigen::Index k = 0; k < e.rows(); ++k) {
    for (Eigen::Index l = 0; l < u.cols(); ++l) {
      if (!std::isfinite(u(k, l))) {
        at(k, internal::Concat("u_", config.correction_inputs[static_cast<std::size_t>(l)]),
           u(k, l), true);
        return d;
      }
    }
    for (Eigen::Index i = 0; i < e.cols(); ++i) {
      if (!std::isfinite(e(k, i))) {
        at(k, internal::Concat("e_", i), e(k, i), true);
        return d;
      }
    }
  }
  Eigen::Index k = 0, i = 0;
  if (e.size() > 0) e.cwiseAbs().maxCoeff(&k, &i);
  at(k, internal::Concat("e_", i), e.size() > 0 ? e(k, i) : 0.0, false);
  return d;
}

// "first value not finite: u_0 = inf at sample 218 (t = 0.218 s)".
std::string DivergenceText(const LtiSandboxSummary::Divergence& d) {
  std::ostringstream os;
  os << (d.non_finite ? "first value not finite: " : "largest error: ") << d.signal << " = "
     << d.value << " at sample " << d.sample << " (t = " << d.time_s << " s)";
  return os.str();
}

}  // namespace

std::string LtiSandboxSummary::BriefReport() const {
  std::ostringstream os;
  os << ToString(law) << ": " << trials_run << " trials";
  if (error_norms.size() > 0) {
    os.precision(2);
    os << std::scientific << ", |e| " << error_norms(0) << " -> "
       << error_norms(error_norms.size() - 1);
    os << std::defaultfloat;
  }
  os << " (" << ToString(termination) << (message.empty() ? "" : ": " + message) << ")";
  os.precision(3);
  os << ", " << total_time_s << " s";
  return os.str();
}

LtiSandboxResult RunLtiSandbox(const LtiSandboxConfig& config,
                               const SandboxTrialCallback& on_trial) {
  std::string why;
  ILC_CHECK_ARGUMENT(config.IsValid(&why), "RunLtiSandbox: invalid configuration: ", why);
  const double start = Now();
  const Eigen::Index n = config.samples(), p = config.outputs();
  const SandboxLaw& law = config.law;
  LtiSandboxResult result;
  LtiSandboxSummary& summary = result.summary;
  summary.law = law.kind;

  // The law, built once.
  const StateSpace model_c = CorrectionModel(config.model, config.correction_inputs);
  std::unique_ptr<LearningLaw> learning_law;
  try {
  switch (law.kind) {
    case SandboxLawKind::kNormOptimal:
    case SandboxLawKind::kConstrainedNormOptimal: {
      NormOptimalLawOptions options;
      options.solver = law.solver;
      options.weights.Q = Weight::Block(law.Q);
      if (law.R.size() > 0 && !law.R.isZero(0.0)) options.weights.R = Weight::Block(law.R);
      if (law.S.size() > 0 && !law.S.isZero(0.0)) options.weights.S = Weight::Block(law.S);
      options.constraints = law.constraints;
      auto norm_optimal = std::make_unique<NormOptimalLaw>(LiftedSystem(model_c, n), options);
      summary.setup = norm_optimal->setup();
      learning_law = std::move(norm_optimal);
      break;
    }
    case SandboxLawKind::kPlantInverse: {
      SerialIlcChannel channel("sandbox", PlantInverse::FromStateSpace(model_c, law.inversion),
                               QFilter(law.q_filter, config.sample_time()),
                               SerialIlcOptions{law.order, law.gain, 0.0, 0.0});
      const StateSpace plant_c = CorrectionModel(config.plant, config.correction_inputs);
      const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(1024, 0.0, 0.5 / config.sample_time());
      summary.frequency_factor = ConvergenceFactor(channel, plant_c, f).max_factor;
      learning_law = std::make_unique<SerialLaw>(SerialIlc({std::move(channel)}));
      break;
    }
    case SandboxLawKind::kGradient:
      learning_law =
          std::make_unique<GradientLaw>(LiftedSystem(model_c, n), GradientLawOptions{law.step});
      summary.lifted_factor = LiftedFactor(config, model_c);
      break;
    case SandboxLawKind::kPd:
      learning_law = std::make_unique<PdLaw>(PdOptions(law));
      summary.lifted_factor = LiftedFactor(config, model_c);
      break;
  }
  } catch (const std::invalid_argument& e) {
    // The configuration parsed, but its law cannot be built on its model:
    // said in the configuration's keys.
    throw LawSetupError(config, e.what());
  }
  summary.setup_time_s = Now() - start;

  summary.error_norms.resize(config.trials);
  summary.error_rms.resize(config.trials);
  summary.correction_norms.resize(config.trials);
  summary.termination = LtiSandboxSummary::Termination::kCompleted;
  LtiTrialPlant plant(config.plant, config.reference, config.reference_inputs,
                      config.correction_inputs);
  TrialLoopOptions loop;
  loop.trials = config.trials;
  // The loop reuses its signals' storage; the history of every trial is
  // allocated here, before the first trial, and the trials copy into it:
  // a trial allocates nothing (fresh blocks this large are fresh mappings,
  // whose page faults cost as much as the trial's arithmetic).
  loop.keep_signals = false;
  const auto trials = static_cast<std::size_t>(config.trials);
  std::vector<Eigen::MatrixXd> error_history(trials), correction_history(trials);
  for (std::size_t j = 0; j < trials; ++j) {
    error_history[j].resize(n, p);
    correction_history[j].resize(n, config.corrections());
  }
  result.errors.reserve(trials);
  result.corrections.reserve(trials);
  TrialLoopHooks hooks;
  hooks.on_trial = [&](const TrialRecord& trial) {
    const int j = trial.trial;
    const auto slot = static_cast<std::size_t>(j);
    summary.error_norms(j) = trial.error_norm;
    summary.error_rms(j) = trial.error_norm / std::sqrt(static_cast<double>(n * p));
    summary.correction_norms(j) = trial.input.norm();
    summary.trials_run = j + 1;
    result.errors.push_back(std::move(error_history[slot]));
    result.errors.back() = trial.error;
    result.corrections.push_back(std::move(correction_history[slot]));
    result.corrections.back() = trial.input;
    if (on_trial) on_trial(j, result);
  };
  const TrialLoopResult run = RunTrialLoop(*learning_law, plant, loop, hooks);
  summary.updates.reserve(run.updates.size());
  for (const LearningLawSummary& update : run.updates) {
    if (update.norm_optimal) summary.updates.push_back(*update.norm_optimal);
  }
  switch (run.termination) {
    case TrialLoopResult::Termination::kDiverged:
      summary.termination = LtiSandboxSummary::Termination::kDiverged;
      break;
    case TrialLoopResult::Termination::kLawFailed:
      summary.termination = LtiSandboxSummary::Termination::kLawFailed;
      break;
    case TrialLoopResult::Termination::kNotRun:
    case TrialLoopResult::Termination::kCompleted:
      break;
  }
  summary.message = run.message;
  for (int j = summary.trials_run - 1; j >= 0; --j) {
    if (AllFinite(result.errors[static_cast<std::size_t>(j)]) &&
        AllFinite(result.corrections[static_cast<std::size_t>(j)])) {
      summary.last_finite_trial = j;
      break;
    }
  }
  if (summary.termination == LtiSandboxSummary::Termination::kDiverged &&
      summary.trials_run > 0) {
    const auto last = static_cast<std::size_t>(summary.trials_run - 1);
    summary.divergence = LocateDivergence(config, summary.trials_run - 1,
                                          result.corrections[last], result.errors[last]);
    summary.message += "; " + DivergenceText(summary.divergence);
  }
  summary.error_norms.conservativeResize(summary.trials_run);
  summary.error_rms.conservativeResize(summary.trials_run);
  summary.correction_norms.conservativeResize(summary.trials_run);
  summary.total_time_s = Now() - start;
  return result;
}

nlohmann::json SandboxSummaryJson(const LtiSandboxConfig& config, const LtiSandboxResult& result) {
  const LtiSandboxSummary& s = result.summary;
  const SandboxLaw& law = config.law;
  nlohmann::json j;
  j["name"] = config.name;
  j["config"] = config.file;
  j["reference"] = config.reference_file.string();
  j["samples"] = config.samples();
  j["sample_time_s"] = config.sample_time();
  j["outputs"] = config.outputs();
  j["correction_inputs"] = config.correction_inputs;
  j["reference_inputs"] = config.reference_inputs;
  j["trials"] = config.trials;
  j["trials_run"] = s.trials_run;
  nlohmann::json l;
  l["type"] = ToString(law.kind);
  switch (law.kind) {
    case SandboxLawKind::kNormOptimal:
    case SandboxLawKind::kConstrainedNormOptimal:
      l["Q"] = MatrixToJson(law.Q);
      l["R"] = MatrixToJson(law.R);
      l["S"] = MatrixToJson(law.S);
      l["backend"] = ToString(law.solver.backend);
      l["solver"] = SolverOptionsJson(law.solver);
      if (!law.constraints.empty()) {
        nlohmann::json bounds;
        const auto put = [&](const char* key, const Eigen::VectorXd& v) {
          if (v.size() > 0) bounds[key] = VectorToJson(v);
        };
        put("u_min", law.constraints.u_min);
        put("u_max", law.constraints.u_max);
        put("rate_min", law.constraints.rate_min);
        put("rate_max", law.constraints.rate_max);
        put("y_min", law.constraints.y_min);
        put("y_max", law.constraints.y_max);
        l["constraints"] = bounds;
      }
      break;
    case SandboxLawKind::kPlantInverse:
      l["gain"] = law.gain;
      l["inversion"] = NameOf(kInversionMethodNames, law.inversion.method);
      l["q_filter"] = NameOf(kQFilterKindNames, law.q_filter.kind);
      if (law.q_filter.kind == QFilterKind::kButterworth) {
        l["q_order"] = law.q_filter.order;
        l["q_cutoff_hz"] = law.q_filter.cutoff_hz;
      }
      l["q_zero_phase"] = law.q_filter.zero_phase;
      l["frequency_factor"] = s.frequency_factor;
      break;
    case SandboxLawKind::kGradient:
      l["step"] = law.step;
      l["lifted_factor"] = s.lifted_factor;
      break;
    case SandboxLawKind::kPd:
      l["kp"] = MatrixToJson(law.kp);
      l["kd"] = MatrixToJson(law.kd);
      l["preview"] = law.preview;
      l["lifted_factor"] = s.lifted_factor;
      break;
  }
  j["law"] = l;
  j["error_norms"] = VectorToJson(s.error_norms);
  j["error_rms"] = VectorToJson(s.error_rms);
  j["correction_norms"] = VectorToJson(s.correction_norms);
  j["termination"] = ToString(s.termination);
  j["failed"] = !s.IsCompleted();
  j["message"] = s.message;
  if (s.termination == LtiSandboxSummary::Termination::kDiverged && s.divergence.trial >= 0) {
    std::ostringstream value;
    value << s.divergence.value;
    j["divergence"] = {{"trial", s.divergence.trial},
                       {"sample", s.divergence.sample},
                       {"time_s", s.divergence.time_s},
                       {"signal", s.divergence.signal},
                       {"value", value.str()},
                       {"non_finite", s.divergence.non_finite}};
    j["last_logged_trial"] = s.last_finite_trial;
  }
  j["setup_time_s"] = s.setup_time_s;
  j["total_time_s"] = s.total_time_s;
  j["report"] = s.BriefReport();
  j["warnings"] = SandboxWarnings(config);
  if (law.kind == SandboxLawKind::kNormOptimal ||
      law.kind == SandboxLawKind::kConstrainedNormOptimal) {
    nlohmann::json solver;
    solver["setup"] = s.setup.BriefReport();
    solver["setup_time_s"] = s.setup.time_s;
    nlohmann::json updates = nlohmann::json::array();
    for (const NormOptimalSummary& u : s.updates) {
      nlohmann::json x;
      x["termination"] = ToString(u.termination);
      x["message"] = u.message;
      x["iterations"] = u.iterations;
      x["residual"] = u.residual;
      x["time_s"] = u.time_s;
      x["report"] = u.BriefReport();
      if (u.backend == NormOptimalBackend::kIpopt) x["ipopt_status"] = u.ipopt.status_name;
      if (u.backend == NormOptimalBackend::kInteriorPoint) {
        x["ipm_status"] = u.interior_point.status_name;
      }
      updates.push_back(x);
    }
    solver["updates"] = updates;
    j["solver"] = solver;
  }
  return j;
}

SandboxOutputs WriteSandboxOutputs(const LtiSandboxConfig& config, const LtiSandboxResult& result,
                                   const std::filesystem::path& dir, bool quiet_plot) {
  ILC_CHECK_ARGUMENT(!result.errors.empty(), "WriteSandboxOutputs: no trial was run");
  // The folder is replaced whole; one that holds the config or the
  // reference is refused.
  OutputFolder folder(dir, {config.file, config.reference_file}, "--out");
  SandboxOutputs out;
  out.summary = folder.Path("summary.json");
  out.errors = folder.Path("errors.csv");
  out.corrections = folder.Path("corrections.csv");
  out.plot = folder.Path("errors.png");
  const Eigen::Index n = config.samples(), p = config.outputs();
  const double ts = config.sample_time();
  const LtiSandboxSummary& s = result.summary;
  // The last trial the logs hold: the last one run, or for a diverged run
  // the last with finite values only (logs hold finite values only).
  int last = static_cast<int>(std::min(result.errors.size(), result.corrections.size())) - 1;
  while (last >= 0 && !(AllFinite(result.errors[static_cast<std::size_t>(last)]) &&
                        AllFinite(result.corrections[static_cast<std::size_t>(last)]))) {
    --last;
  }
  PlotSummary plot;
  if (last >= 0) {
    const Eigen::MatrixXd& e_first = result.errors.front();
    const Eigen::MatrixXd& e_last = result.errors[static_cast<std::size_t>(last)];
    const Eigen::MatrixXd& u_last = result.corrections[static_cast<std::size_t>(last)];
    Log errors = Log::WithUniformTime(n, ts);
    for (Eigen::Index i = 0; i < p; ++i) {
      errors.AddColumn(internal::Concat("e_first_", i), "", e_first.col(i));
      errors.AddColumn(internal::Concat("e_last_", i), "", e_last.col(i));
    }
    WriteLog(out.errors, errors);
    Log corrections = Log::WithUniformTime(n, ts);
    for (Eigen::Index l = 0; l < config.corrections(); ++l) {
      corrections.AddColumn(
          internal::Concat("u_", config.correction_inputs[static_cast<std::size_t>(l)]), "",
          u_last.col(l));
    }
    WriteLog(out.corrections, corrections);

    // The norms up to the first that is not finite (one overflows while
    // every value is finite): without any, no plot.
    Eigen::Index shown = 0;
    while (shown < s.error_norms.size() && std::isfinite(s.error_norms(shown))) ++shown;
    if (shown == 0) {
      plot.message = "no trial with a finite error norm to plot";
      out.plot_report = "no plot: " + plot.message;
    } else {
      Figure figure;
      figure.title = config.name.empty() ? "LTI sandbox" : "LTI sandbox: " + config.name;
      figure.columns = 1;
      PlotPanel& norms =
          figure.AddPanel(std::string("error norm per trial (") + ToString(s.law) + ")",
                          PlotAxis::Make("trial"), PlotAxis::Make("|e|_2", "", /*log_scale=*/true));
      norms
          .AddLine("|e_j|_2",
                   Eigen::VectorXd::LinSpaced(shown, 0.0, static_cast<double>(shown - 1)),
                   s.error_norms.head(shown))
          .style = SeriesStyle::kLinesPoints;
      PlotPanel& signals = figure.AddPanel("first and last error", PlotAxis::Make("time", "s"),
                                           PlotAxis::Make("error"));
      const Eigen::VectorXd t = errors.Time();
      for (Eigen::Index i = 0; i < p; ++i) {
        signals.AddLine(internal::Concat("trial 0, output ", i), t, e_first.col(i));
        signals.AddLine(internal::Concat("trial ", last, ", output ", i), t, e_last.col(i));
      }
      PlotOptions plot_options;
      plot_options.quiet = quiet_plot;
      plot = RenderFigure(figure, out.plot, plot_options);
      PlotSummary shown_plot = plot;  // reported where the file ends up, not in the staging folder
      shown_plot.output = dir / out.plot.filename();
      out.plot_report = shown_plot.BriefReport();
    }
  } else {
    plot.message = "no trial with finite values to log or plot";
    out.plot_report = "no plot: " + plot.message;
  }

  nlohmann::json summary = SandboxSummaryJson(config, result);
  const bool drawn = plot.status != PlotStatus::kNotRun;
  summary["plot"] = {{"file", drawn ? out.plot.filename().string() : std::string()},
                     {"status", ToString(plot.status)},
                     {"message", plot.message}};
  WriteJson(out.summary, summary);
  folder.Commit();
  out.summary = dir / out.summary.filename();
  if (last >= 0) {
    out.errors = dir / out.errors.filename();
    out.corrections = dir / out.corrections.filename();
  } else {
    out.errors.clear();
    out.corrections.clear();
  }
  if (drawn) {
    out.plot = dir / out.plot.filename();
  } else {
    out.plot.clear();
  }
  return out;
}

}  // namespace ilc::studies
