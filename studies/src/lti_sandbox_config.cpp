#include "ilc/studies/lti_sandbox.h"

// Reading and checking the `ilc lti` configuration (ParseLtiSandboxConfig,
// LtiSandboxConfig::IsValid, SandboxWarnings), apart from the sandbox's run
// and outputs (lti_sandbox.cpp).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>
#include <stdexcept>
#include <vector>

#include "design_config.h"
#include "ilc/core/errors.h"
#include "ilc/io/log.h"
#include "ilc/design/learning_law.h"
#include "ilc/design/lifted.h"

namespace ilc::studies {

using namespace ::ilc::design;
namespace {

namespace fs = std::filesystem;

using ::ilc::internal::Fail;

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

}  // namespace ilc::studies
