// The array-level API of ilc._core: LTI and LTV models, lifted systems,
// the norm-optimal law (every backend, with constraints), the serial law,
// Butterworth and zero-phase filters, and estimators on arrays. numpy
// arrays are passed to the C++ functions as Eigen::Ref where the layout
// allows (float64; 1-D arrays without copies, 2-D arrays copied when not
// column-major); results are returned as new arrays. Long computations run
// with the GIL released.
//
// Supervectors are sample-major, as in design/lifted.h: u = [u[0]; ...;
// u[N-1]] (N m entries), e and y likewise (N p).
#include <memory>
#include <string>
#include <vector>

#include "convert.h"
#include "ilc/core/filter.h"
#include "ilc/core/lti.h"
#include "ilc/core/ltv.h"
#include "ilc/design/lifted.h"
#include "ilc/design/norm_optimal.h"
#include "ilc/design/serial_ilc.h"
#include "ilc/design/zpetc.h"
#include "ilc/identification/damped_sinusoid.h"
#include "ilc/identification/drive_models.h"
#include "ilc/identification/equation_error.h"
#include "ilc/identification/output_error.h"
#include "ilc/identification/modal_model.h"

namespace ilc::python {
namespace {

using design::NormOptimalBackend;
using RefVec = Eigen::Ref<const Eigen::VectorXd>;
using RefMat = Eigen::Ref<const Eigen::MatrixXd>;

NormOptimalBackend BackendFromName(const std::string& name) {
  for (NormOptimalBackend b :
       {NormOptimalBackend::kRiccati, NormOptimalBackend::kCholmod,
        NormOptimalBackend::kDenseReference, NormOptimalBackend::kIpopt,
        NormOptimalBackend::kInteriorPoint}) {
    if (name == design::ToString(b)) return b;
  }
  std::string names;
  for (NormOptimalBackend b :
       {NormOptimalBackend::kRiccati, NormOptimalBackend::kCholmod,
        NormOptimalBackend::kDenseReference, NormOptimalBackend::kIpopt,
        NormOptimalBackend::kInteriorPoint}) {
    names += (names.empty() ? "" : ", ") + std::string(design::ToString(b));
  }
  throw std::invalid_argument("backend must be one of " + names + ", got '" + name + "'");
}

// A weight from numpy: None (zero), a scalar (times the identity), a 1-D
// array (a constant diagonal), a 2-D array (a constant block), a 3-D array
// N x c x c (a block per sample).
design::Weight WeightFrom(const py::object& value, Eigen::Index channels, const char* name) {
  if (value.is_none()) return {};
  const py::array_t<double, py::array::c_style | py::array::forcecast> a(value);
  switch (a.ndim()) {
    case 0:
      return design::Weight::Diagonal(Eigen::VectorXd::Constant(channels, *a.data()));
    case 1:
      return design::Weight::Diagonal(Eigen::Map<const Eigen::VectorXd>(a.data(), a.shape(0)));
    case 2: {
      Eigen::MatrixXd block(a.shape(0), a.shape(1));
      for (Eigen::Index i = 0; i < block.rows(); ++i) {
        for (Eigen::Index j = 0; j < block.cols(); ++j) block(i, j) = *a.data(i, j);
      }
      return design::Weight::Block(block);
    }
    case 3: {
      std::vector<Eigen::MatrixXd> blocks(static_cast<std::size_t>(a.shape(0)));
      for (std::size_t k = 0; k < blocks.size(); ++k) {
        blocks[k].resize(a.shape(1), a.shape(2));
        for (Eigen::Index i = 0; i < a.shape(1); ++i) {
          for (Eigen::Index j = 0; j < a.shape(2); ++j) {
            blocks[k](i, j) = *a.data(static_cast<py::ssize_t>(k), i, j);
          }
        }
      }
      return design::Weight::BlockPerSample(std::move(blocks));
    }
    default:
      throw std::invalid_argument(std::string("weight ") + name +
                                  ": expected a scalar or an array of 1, 2 or 3 dimensions");
  }
}

Eigen::VectorXd Bound(const py::object& value) {
  if (value.is_none()) return {};
  return value.cast<Eigen::VectorXd>();
}

py::dict SummaryDict(const design::NormOptimalSummary& s) {
  py::dict d;
  d["termination"] = design::ToString(s.termination);
  d["backend"] = design::ToString(s.backend);
  d["message"] = s.message;
  d["iterations"] = s.iterations;
  d["residual"] = s.residual;
  d["primal_infeasibility"] = s.primal_infeasibility;
  d["dual_infeasibility"] = s.dual_infeasibility;
  d["predicted_error_norm"] = s.predicted_error_norm;
  d["time_s"] = s.time_s;
  d["solved"] = s.IsSolved();
  return d;
}

// The norm-optimal law with its options and the system it was set up for.
class NormOptimal {
 public:
  NormOptimal(const std::string& backend, bool compute_residual, const py::dict& options) {
    design::NormOptimalOptions o;
    o.backend = BackendFromName(backend);
    o.compute_residual = compute_residual;
    OptionReader r("NormOptimal", options);
    r.Get("riccati_stationary_tolerance", &o.riccati_stationary_tolerance);
    r.Get("cholmod_penalty", &o.cholmod_penalty);
    r.Get("cholmod_tolerance", &o.cholmod_tolerance);
    r.Get("cholmod_max_refinements", &o.cholmod_max_refinements);
    r.Get("ipm_tolerance", &o.ipm_tolerance);
    r.Get("ipm_max_iterations", &o.ipm_max_iterations);
    r.Get("ipm_warm_start", &o.ipm_warm_start);
    r.Get("ipopt_tolerance", &o.ipopt_tolerance);
    r.Get("ipopt_max_iterations", &o.ipopt_max_iterations);
    r.Get("ipopt_warm_start", &o.ipopt_warm_start);
    r.Get("ipopt_block_samples", &o.ipopt_block_samples);
    r.Finish();
    law_ = std::make_unique<design::NormOptimalIlc>(o);
  }

  py::dict Setup(const design::LiftedSystem& system, const py::object& Q, const py::object& S,
                 const py::object& R, const py::object& u_min, const py::object& u_max,
                 const py::object& rate_min, const py::object& rate_max, const py::object& y_min,
                 const py::object& y_max) {
    design::NormOptimalWeights w;
    w.Q = WeightFrom(Q, system.outputs(), "Q");
    w.S = WeightFrom(S, system.inputs(), "S");
    w.R = WeightFrom(R, system.inputs(), "R");
    design::NormOptimalConstraints c;
    c.u_min = Bound(u_min);
    c.u_max = Bound(u_max);
    c.rate_min = Bound(rate_min);
    c.rate_max = Bound(rate_max);
    c.y_min = Bound(y_min);
    c.y_max = Bound(y_max);
    design::NormOptimalSetupSummary s;
    {
      py::gil_scoped_release release;
      s = law_->Setup(system, w, c);
    }
    py::dict d;
    d["backend"] = design::ToString(s.backend);
    d["time_s"] = s.time_s;
    d["variables"] = s.variables;
    d["factor_nonzeros"] = s.factor_nonzeros;
    d["riccati_stages"] = s.riccati_stages;
    return d;
  }

  py::tuple Update(const RefVec& u, const RefVec& e, const py::object& y) {
    Eigen::VectorXd next;
    design::NormOptimalSummary s;
    if (y.is_none()) {
      py::gil_scoped_release release;
      s = law_->Update(u, e, &next);
    } else {
      const Eigen::VectorXd yj = y.cast<Eigen::VectorXd>();
      py::gil_scoped_release release;
      s = law_->Update(u, e, yj, &next);
    }
    return py::make_tuple(next, SummaryDict(s));
  }

 private:
  std::unique_ptr<design::NormOptimalIlc> law_;
};

design::PlantInverseOptions InversionFrom(const std::string& method) {
  design::PlantInverseOptions o;
  if (method == "exact") {
    o.method = design::InversionMethod::kExact;
  } else if (method == "zpetc") {
    o.method = design::InversionMethod::kZpetc;
  } else if (method == "stable") {
    o.method = design::InversionMethod::kStableInversion;
  } else {
    throw std::invalid_argument("inversion must be one of exact, zpetc, stable, got '" + method +
                                "'");
  }
  return o;
}

// A drive model's parameters from a dict {name: initial value, or {value,
// fixed, lower, upper, scale}}; names not given keep DefaultParameters'.
identification::ParameterSet DriveParameters(const identification::DriveModelOptions& model,
                                             const py::dict& given) {
  identification::ParameterSet set = identification::DefaultParameters(model);
  for (const auto& [key, value] : given) {
    const std::string name = py::str(key).cast<std::string>();
    if (set.IndexOf(name) < 0) {
      std::string names;
      for (const auto& spec : set.specs()) names += (names.empty() ? "" : ", ") + spec.name;
      throw std::invalid_argument("parameters: the model has no parameter '" + name +
                                  "'; expected one of: " + names);
    }
    identification::ParameterSpec& spec = set.at(name);
    if (py::isinstance<py::dict>(value)) {
      OptionReader r("parameters." + name, py::reinterpret_borrow<py::dict>(value));
      r.Get("value", &spec.initial);
      r.Get("fixed", &spec.fixed);
      r.Get("lower", &spec.lower);
      r.Get("upper", &spec.upper);
      r.Get("scale", &spec.scale);
      r.Finish();
    } else {
      spec.initial = py::cast<double>(value);
    }
  }
  set.Validate();
  return set;
}

py::dict EstimatesDict(const identification::EstimatedParameters& e) {
  py::dict d;
  for (const identification::ParameterEstimate& p : e.parameters) {
    py::dict one;
    one["estimate"] = p.estimate;
    one["std"] = p.std;
    one["unit"] = p.unit;
    one["fixed"] = p.fixed;
    one["at_bound"] = p.at_bound;
    d[py::str(p.name)] = one;
  }
  return d;
}

}  // namespace

void RegisterArrays(py::module_& m) {
  // --- LTI and LTV models ---------------------------------------------------
  py::class_<StateSpace>(m, "StateSpace",
                         "x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k] (sample_time > 0, s) "
                         "or x' = A x + B u (sample_time = 0). A n x n, B n x m, C p x n, D p x m.")
      .def(py::init([](const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                       const Eigen::MatrixXd& C, const Eigen::MatrixXd& D, double sample_time) {
             StateSpace s{A, B, C, D, sample_time};
             ValidateStateSpace(s, "StateSpace");
             return s;
           }),
           py::arg("A"), py::arg("B"), py::arg("C"), py::arg("D"), py::arg("sample_time") = 0.0)
      .def_readwrite("A", &StateSpace::A)
      .def_readwrite("B", &StateSpace::B)
      .def_readwrite("C", &StateSpace::C)
      .def_readwrite("D", &StateSpace::D)
      .def_readwrite("sample_time", &StateSpace::sample_time)
      .def_property_readonly("states", &StateSpace::states)
      .def_property_readonly("inputs", &StateSpace::inputs)
      .def_property_readonly("outputs", &StateSpace::outputs)
      .def(
          "simulate",
          [](const StateSpace& s, const RefMat& u, const Eigen::VectorXd& x0) {
            py::gil_scoped_release release;
            return Eigen::MatrixXd(Simulate(s, u, x0));
          },
          py::arg("u"), py::arg("x0") = Eigen::VectorXd(),
          "Response y (N x p) of a discrete system to u (N x m) from x0 (scipy's dlsim).")
      .def(
          "markov_parameters", [](const StateSpace& s, int K) { return MarkovParameters(s, K); },
          py::arg("K"), "h_0 = D, h_k = C A^(k-1) B, k = 1..K.")
      .def("poles", [](const StateSpace& s) { return Eigen::VectorXcd(Poles(s)); })
      .def("zeros", [](const StateSpace& s) { return Eigen::VectorXcd(Zeros(s)); })
      .def(
          "is_stable", [](const StateSpace& s, double margin) { return IsStable(s, margin); },
          py::arg("margin") = 0.0)
      .def("dc_gain", [](const StateSpace& s) { return Eigen::MatrixXd(DcGain(s)); })
      .def(
          "discretize",
          [](const StateSpace& s, double sample_time, const std::string& method) {
            DiscretizationOptions o;
            if (method == "zoh") {
              o.method = DiscretizationMethod::kZeroOrderHold;
            } else if (method == "tustin") {
              o.method = DiscretizationMethod::kTustin;
            } else {
              throw std::invalid_argument("method must be zoh or tustin, got '" + method + "'");
            }
            return Discretize(s, sample_time, o);
          },
          py::arg("sample_time"), py::arg("method") = "zoh",
          "The discrete system at sample_time (s): zero-order hold or Tustin.");
  m.def(
      "series", [](const StateSpace& g1, const StateSpace& g2) { return Series(g1, g2); },
      py::arg("g1"), py::arg("g2"), "g2 after g1.");
  m.def("lift_ltv",
        [](const std::vector<Eigen::MatrixXd>& A, const std::vector<Eigen::MatrixXd>& B,
           const std::vector<Eigen::MatrixXd>& C, const std::vector<Eigen::MatrixXd>& D,
           double sample_time) {
          LinearTimeVarying s{A, B, C, D, sample_time};
          ValidateLinearTimeVarying(s, "LTV system");
          const LiftedMaps maps = Lift(s);
          return py::make_tuple(maps.G, maps.O);
        },
        py::arg("A"), py::arg("B"), py::arg("C"), py::arg("D"), py::arg("sample_time"),
        "Dense lifted maps (G, O) of an LTV model, y = G u + O x0 (core/ltv.h).");

  // --- Lifted systems ---------------------------------------------------------
  py::class_<design::LiftedSystem>(
      m, "LiftedSystem",
      "The supervector map y = G u of a discrete LTI or LTV model over N samples (design/lifted.h).")
      .def(py::init([](const StateSpace& model, Eigen::Index samples, Eigen::Index input_delay,
                       int relative_degree) {
             design::LiftedSystemOptions o;
             o.input_delay = input_delay;
             o.relative_degree = relative_degree;
             return design::LiftedSystem(model, samples, o);
           }),
           py::arg("model"), py::arg("samples"), py::arg("input_delay") = 0,
           py::arg("relative_degree") = -1)
      .def(py::init([](std::vector<Eigen::MatrixXd> A, std::vector<Eigen::MatrixXd> B,
                       std::vector<Eigen::MatrixXd> C, std::vector<Eigen::MatrixXd> D,
                       double sample_time, Eigen::Index input_delay, int relative_degree) {
             design::LiftedSystemOptions o;
             o.input_delay = input_delay;
             o.relative_degree = relative_degree;
             return design::LiftedSystem(
                 design::LtvSystem{std::move(A), std::move(B), std::move(C), std::move(D),
                                   sample_time},
                 o);
           }),
           py::arg("A"), py::arg("B"), py::arg("C"), py::arg("D"), py::arg("sample_time"),
           py::arg("input_delay") = 0, py::arg("relative_degree") = -1,
           "An LTV model: lists of N matrices each.")
      .def_property_readonly("samples", &design::LiftedSystem::samples)
      .def_property_readonly("states", &design::LiftedSystem::states)
      .def_property_readonly("inputs", &design::LiftedSystem::inputs)
      .def_property_readonly("outputs", &design::LiftedSystem::outputs)
      .def_property_readonly("relative_degree", &design::LiftedSystem::relative_degree)
      .def_property_readonly("shift", &design::LiftedSystem::shift)
      .def(
          "apply",
          [](const design::LiftedSystem& g, const RefVec& u) {
            Eigen::VectorXd y;
            py::gil_scoped_release release;
            g.Apply(u, &y);
            return y;
          },
          py::arg("u"), "y = G u (N p) by simulation.")
      .def(
          "apply_transpose",
          [](const design::LiftedSystem& g, const RefVec& y) {
            Eigen::VectorXd u;
            py::gil_scoped_release release;
            g.ApplyTranspose(y, &u);
            return u;
          },
          py::arg("y"), "u = G^T y (N m) by the adjoint simulation.")
      .def(
          "dense",
          [](const design::LiftedSystem& g) {
            py::gil_scoped_release release;
            return g.Dense();
          },
          "The dense N p x N m matrix G (small N).");

  // --- Norm-optimal law -------------------------------------------------------
  py::class_<NormOptimal>(
      m, "NormOptimal",
      "u_{j+1} = u_j + argmin |e_j - G du|_Q^2 + |du|_S^2 + |u_j + du|_R^2 (Amann, Owens, Rogers "
      "1996, eq. 8), optionally with bounds (backends ipopt, ipm). Backends: riccati, cholmod, "
      "dense, ipopt, ipm. Further options of design::NormOptimalOptions by name as keywords.")
      .def(py::init([](const std::string& backend, bool compute_residual, const py::kwargs& kw) {
             return NormOptimal(backend, compute_residual, kw);
           }),
           py::arg("backend") = "riccati", py::arg("compute_residual") = false)
      .def("setup", &NormOptimal::Setup, py::arg("system"), py::arg("Q"),
           py::arg("S") = py::none(), py::arg("R") = py::none(), py::arg("u_min") = py::none(),
           py::arg("u_max") = py::none(), py::arg("rate_min") = py::none(),
           py::arg("rate_max") = py::none(), py::arg("y_min") = py::none(),
           py::arg("y_max") = py::none(),
           "Factors the law for a LiftedSystem. Q on the p outputs, S and R on the m inputs: a "
           "scalar, a diagonal, a block or N blocks.")
      .def("update", &NormOptimal::Update, py::arg("u"), py::arg("e"), py::arg("y") = py::none(),
           "(u_{j+1}, summary) from u_j (N m) and e_j (N p); y_j (N p) for output bounds.");

  // --- Serial law -------------------------------------------------------------
  m.def(
      "serial_update",
      [](const StateSpace& model, const RefVec& correction, const RefVec& error, double gain,
         const std::string& inversion, const std::string& q_filter, int q_order,
         double q_cutoff_hz, bool zero_phase, bool filter_before_learning) {
        design::QFilterOptions q;
        if (q_filter == "butterworth") {
          q.kind = design::QFilterKind::kButterworth;
        } else if (q_filter == "none") {
          q.kind = design::QFilterKind::kNone;
        } else {
          throw std::invalid_argument("q_filter must be butterworth or none, got '" + q_filter +
                                      "'");
        }
        q.order = q_order;
        q.cutoff_hz = q_cutoff_hz;
        q.zero_phase = zero_phase;
        design::SerialIlcOptions o;
        o.learning_gain = gain;
        o.order = filter_before_learning ? design::LearningOrder::kFilterBeforeLearning
                                         : design::LearningOrder::kFilterAfterLearning;
        const design::SerialIlcChannel channel(
            "channel", design::PlantInverse::FromStateSpace(model, InversionFrom(inversion)),
            design::QFilter(q, model.sample_time), o);
        py::gil_scoped_release release;
        return Eigen::VectorXd(channel.Update(correction, error));
      },
      py::arg("model"), py::arg("correction"), py::arg("error"), py::arg("gain") = 1.0,
      py::arg("inversion") = "zpetc", py::arg("q_filter") = "butterworth", py::arg("q_order") = 5,
      py::arg("q_cutoff_hz") = 2.0, py::arg("zero_phase") = true,
      py::arg("filter_before_learning") = true,
      "One update of the serial law of design/serial_ilc.h on a SISO channel: r_{j+1} = Q r_j + "
      "g L Q e_j (filter_before_learning) or Q [r_j + g L e_j] (paper eq. 12), L the inverse of "
      "the discrete model.");

  // --- Filters ----------------------------------------------------------------
  py::class_<SosFilter>(m, "SosFilter",
                        "Second-order sections [b0 b1 b2 a0 a1 a2] with a sample rate (Hz); "
                        "filter = scipy's sosfilt, filtfilt = sosfiltfilt, column by column.")
      .def(py::init<const RefMat&, double>(), py::arg("sections"), py::arg("sample_rate_hz"))
      .def_property_readonly("sections", &SosFilter::sections)
      .def_property_readonly("sample_rate_hz", &SosFilter::sample_rate_hz)
      .def("dc_gain", &SosFilter::DcGain)
      .def("frequency_response", &SosFilter::FrequencyResponse, py::arg("frequencies_hz"))
      .def(
          "filter",
          [](const SosFilter& f, const RefMat& x) {
            py::gil_scoped_release release;
            return Eigen::MatrixXd(f.Filter(x));
          },
          py::arg("x"), "Causal filtering of x (N x k, or N) from rest.")
      .def(
          "filtfilt",
          [](const SosFilter& f, const RefMat& x, const std::string& pad_type, int pad_length) {
            FiltFiltOptions o;
            const auto type = FromName(kPadTypeNames, pad_type);
            if (!type) {
              throw std::invalid_argument("pad_type must be odd, even, constant or none, got '" +
                                          pad_type + "'");
            }
            o.pad_type = *type;
            o.pad_length = pad_length;
            py::gil_scoped_release release;
            return Eigen::MatrixXd(f.FiltFilt(x, o));
          },
          py::arg("x"), py::arg("pad_type") = "odd", py::arg("pad_length") = -1,
          "Zero-phase forward-backward filtering of x (N x k).");
  m.def(
      "butterworth",
      [](int order, double cutoff_hz, double sample_rate_hz, const std::string& band) {
        ButterworthSpec s;
        s.order = order;
        s.cutoff_hz = cutoff_hz;
        s.sample_rate_hz = sample_rate_hz;
        if (band == "lowpass") {
          s.band = FilterBand::kLowPass;
        } else if (band == "highpass") {
          s.band = FilterBand::kHighPass;
        } else {
          throw std::invalid_argument("band must be lowpass or highpass, got '" + band + "'");
        }
        return DesignButterworth(s);
      },
      py::arg("order"), py::arg("cutoff_hz"), py::arg("sample_rate_hz"),
      py::arg("band") = "lowpass",
      "The Butterworth filter as second-order sections (scipy's butter(..., output='sos')).");

  // --- Estimators on arrays ---------------------------------------------------
  m.def(
      "fit_damped_sinusoid",
      [](const RefVec& t, const RefVec& y, double f_min_hz, double f_max_hz, int frequencies,
         double damping_min, double damping_max, int dampings) {
        identification::DampedSinusoidOptions o;
        o.f_min_hz = f_min_hz;
        o.f_max_hz = f_max_hz;
        o.frequencies = frequencies;
        o.damping_min = damping_min;
        o.damping_max = damping_max;
        o.dampings = dampings;
        identification::DampedSinusoidFit fit;
        {
          py::gil_scoped_release release;
          fit = identification::FitDampedSinusoid(t, y, o);
        }
        py::dict d;
        d["frequency_hz"] = fit.frequency_hz;
        d["damping"] = fit.damping;
        d["coefficients"] = Eigen::VectorXd(fit.coefficients);
        d["cost"] = fit.cost;
        d["at_range_limit"] = fit.at_range_limit;
        return d;
      },
      py::arg("t"), py::arg("y"), py::arg("f_min_hz") = 2.5, py::arg("f_max_hz") = 6.0,
      py::arg("frequencies") = 351, py::arg("damping_min") = 0.005, py::arg("damping_max") = 0.2,
      py::arg("dampings") = 30,
      "Grid fit of a damped sinusoid to (t, y) (identification/damped_sinusoid.h).");
  m.def(
      "estimate_drive",
      [](double sample_time, const Eigen::VectorXd& input, const Eigen::MatrixXd& outputs,
         const std::string& kind, const std::string& load_motion,
         double friction_velocity_scale, const py::dict& parameters, const std::string& method,
         int shooting_interval) {
        identification::DriveModelOptions model;
        if (kind == "rigid") {
          model.kind = identification::DriveKind::kRigid;
        } else if (kind == "two_mass") {
          model.kind = identification::DriveKind::kTwoMass;
        } else if (kind == "two_stage") {
          model.kind = identification::DriveKind::kTwoStage;
        } else {
          throw std::invalid_argument("kind must be rigid, two_mass or two_stage, got '" + kind +
                                      "'");
        }
        if (load_motion != "rotary" && load_motion != "linear") {
          throw std::invalid_argument("load_motion must be rotary or linear, got '" +
                                      load_motion + "'");
        }
        model.load_motion = load_motion == "linear" ? identification::LoadMotion::kLinear
                                                    : identification::LoadMotion::kRotary;
        model.friction_velocity_scale = friction_velocity_scale;
        const identification::ParameterSet set = DriveParameters(model, parameters);
        std::vector<identification::DriveData> data(1);
        data[0].name = "data";
        data[0].sample_time = sample_time;
        data[0].input = input;
        data[0].outputs = outputs;
        identification::EstimatedParameters estimates;
        std::string termination, report;
        if (method == "equation_error") {
          identification::EquationErrorSummary s;
          {
            py::gil_scoped_release release;
            s = identification::EstimateEquationError(model, set, data, {});
          }
          estimates = s.result;
          termination = identification::ToString(s.termination);
          report = s.BriefReport();
        } else if (method == "output_error") {
          identification::OutputErrorOptions o;
          o.shooting_interval = shooting_interval;
          identification::OutputErrorSummary s;
          {
            py::gil_scoped_release release;
            s = identification::EstimateOutputError(model, set, data, o);
          }
          estimates = s.result;
          termination = identification::ToString(s.termination);
          report = s.BriefReport();
        } else {
          throw std::invalid_argument("method must be equation_error or output_error, got '" +
                                      method + "'");
        }
        py::dict d;
        d["parameters"] = EstimatesDict(estimates);
        d["termination"] = termination;
        d["report"] = report;
        return d;
      },
      py::arg("sample_time"), py::arg("input"), py::arg("outputs"), py::arg("kind") = "rigid",
      py::arg("load_motion") = "rotary", py::arg("friction_velocity_scale") = 1e-3,
      py::arg("parameters") = py::dict(), py::arg("method") = "output_error",
      py::arg("shooting_interval") = 100,
      "Grey-box drive parameters from one experiment on arrays (identification/"
      "equation_error.h, output_error.h): input (N, the drive torque), outputs (N x outputs "
      "of the model, e.g. the position); parameters: {name: initial or {value, fixed, lower, "
      "upper, scale}}.");
  m.def(
      "estimate_modal_model",
      [](const RefMat& x, const RefMat& y, double sample_time) {
        identification::ModalModelSummary s;
        {
          py::gil_scoped_release release;
          s = identification::EstimateModalModel(x, y, sample_time);
        }
        py::dict d;
        d["mode_hz"] = s.model.mode_hz;
        d["damping"] = s.model.damping;
        d["g"] = s.model.g;
        d["b1"] = s.model.b1;
        d["b2"] = s.model.b2;
        d["lowpass_hz"] = s.model.lowpass_hz;
        d["lowpass"] = s.model.lowpass;
        d["cost"] = s.cost;
        d["fit_nrmse"] = s.fit_nrmse;
        d["at_range_limit"] = s.at_range_limit;
        d["model"] = identification::ModalModelStateSpace(s.model);
        return d;
      },
      py::arg("x"), py::arg("y"), py::arg("sample_time"),
      "The MIMO modal model from inputs x (N x m) to outputs y (N x p) by separable least "
      "squares (identification/modal_model.h).");
}

}  // namespace ilc::python
