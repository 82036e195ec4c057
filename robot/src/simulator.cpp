#include "ilc/robot/simulator.h"

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <sstream>

#include "ilc/core/errors.h"
#include "ilc/core/run_errors.h"
#include "ilc/robot/drives.h"
#include "ilc/robot/plant.h"
#include "ilc/robot/vibration.h"
#include "ilc/core/trajectory.h"

namespace ilc::robot {
namespace {

using ::ilc::internal::Fail;

bool PositiveFinite(double v) { return std::isfinite(v) && v > 0.0; }

// Above this any state (m, rad, m/s, rad/s, motor rad) has left the robot's
// range long before it overflows: the integration is unstable.
constexpr double kDivergedState = 1e12;

// RK4 is stable for an undamped mode while omega h <= 2 sqrt(2).
constexpr double kRk4StabilityLimit = 2.8;

// The message of a simulation that diverged at time t (s): names the drive
// whose fastest mode the step h (s) cannot integrate, if there is one, with
// the keys of the robot parameter file that set it.
std::string DivergenceMessage(const RobotParameters& parameters, const RobotModel& plant,
                              const Vector8& q0, double t, double h) {
  std::ostringstream os;
  os.precision(3);
  os << "the simulation diverged at t = " << t << " s";
  RobotData data;
  ComputeMassMatrix(plant, q0, data);
  const double limit_hz = kRk4StabilityLimit / (2.0 * M_PI * h);
  int fastest = -1;
  double fastest_hz = 0.0;
  for (int j = 0; j < kNumJoints; ++j) {
    const int c = kJointCoordinate[static_cast<std::size_t>(j)];
    const double f = TwoStageFastestModeHz(parameters.drives[static_cast<std::size_t>(j)],
                                           std::max(data.M(c, c), 1e-300));
    if (std::isfinite(f) && f > fastest_hz) {
      fastest_hz = f;
      fastest = j;
    }
  }
  if (fastest >= 0 && fastest_hz > limit_hz) {
    os << ": the fastest mode of drives.joint" << fastest + 1 << ", " << fastest_hz
       << " Hz ('jm_kgm2', 'ji_kgm2', 'kr1_nm_per_rad', 'kr2', 'n1', 'n2'), is above the "
       << limit_hz << " Hz the " << h * 1e3 << " ms integration step resolves";
  } else {
    os << ": an inertia far below ('jm_kgm2', 'ji_kgm2', 'izz_kgm2', 'mass_kg') or a stiffness "
          "far above ('kr1_nm_per_rad', 'kr2', 'k3_nm_per_rad') the shipped robot file's makes "
          "the plant too fast to simulate";
  }
  return os.str();
}

// Adds tau_r = P_mu_hat^-1 r_q (file comment of simulator.h) to tau_ff:
// the motor torque that moves the nominal equivalent drive's motor along
// r_q (motor rad) with the load J_l(t) (load units) on its spring.
void AddCorrectionFeedforward(const EquivalentDrive& d, const Eigen::VectorXd& load_inertia,
                              const Eigen::VectorXd& r, double T,
                              Eigen::Ref<Eigen::VectorXd> tau_ff) {
  const Eigen::Index n = r.size();
  auto rate = [&](Eigen::Index k) {
    const Eigen::Index a = std::max<Eigen::Index>(k - 1, 0),
                       b = std::min<Eigen::Index>(k + 1, n - 1);
    return (r(b) - r(a)) / (T * static_cast<double>(b - a));
  };
  auto acceleration = [&](Eigen::Index k) {
    if (n < 3) return 0.0;
    const Eigen::Index c = std::clamp<Eigen::Index>(k, 1, n - 2);
    return (r(c + 1) - 2.0 * r(c) + r(c - 1)) / (T * T);
  };
  // Load spring force input f = (d_req r' + k_req r) / N_eq.
  auto force = [&](Eigen::Index k) { return (d.d_req * rate(k) + d.k_req * r(k)) / d.n_eq; };
  // x = [z, z'] with J_l z'' + (d_l + d_req) z' + k_req z = f, trapezoidal rule.
  const double c = d.dl + d.d_req, kr = d.k_req;
  Eigen::Vector2d x(force(0) / kr, 0.0);
  double f_prev = force(0);
  for (Eigen::Index k = 0; k < n; ++k) {
    if (k > 0) {
      const double f = force(k);
      Eigen::Matrix2d a_prev, a_next;
      a_prev << 0.0, 1.0, -kr / load_inertia(k - 1), -c / load_inertia(k - 1);
      a_next << 0.0, 1.0, -kr / load_inertia(k), -c / load_inertia(k);
      const Eigen::Vector2d b(0.0, 0.5 * T * (f_prev / load_inertia(k - 1) + f / load_inertia(k)));
      x = (Eigen::Matrix2d::Identity() - 0.5 * T * a_next)
              .partialPivLu()
              .solve((Eigen::Matrix2d::Identity() + 0.5 * T * a_prev) * x + b);
      f_prev = f;
    }
    const double rd = rate(k);
    tau_ff(k) += d.j_eq * acceleration(k) + d.d_eq * rd +
                 (d.k_req * (r(k) / d.n_eq - x(0)) + d.d_req * (rd / d.n_eq - x(1))) / d.n_eq;
  }
}

}  // namespace

bool NominalModelOptions::IsValid(std::string* why) const {
  if (!PositiveFinite(inertia_scale))
    return Fail(why, internal::Concat("nominal.inertia_scale must be > 0, got ", inertia_scale));
  if (!PositiveFinite(stiffness_scale))
    return Fail(why,
                internal::Concat("nominal.stiffness_scale must be > 0, got ", stiffness_scale));
  return true;
}

bool ControllerOptions::IsValid(std::string* why) const {
  for (int j = 0; j < kNumJoints; ++j) {
    if (!PositiveFinite(velocity_bandwidth_hz[j]))
      return Fail(why, internal::Concat("controller.velocity_bandwidth_hz[", j,
                                        "] must be > 0, got ", velocity_bandwidth_hz[j]));
    if (!(std::isfinite(position_bandwidth_hz[j]) && position_bandwidth_hz[j] >= 0))
      return Fail(why, internal::Concat("controller.position_bandwidth_hz[", j,
                                        "] must be >= 0, got ", position_bandwidth_hz[j]));
  }
  if (!PositiveFinite(rate_hz))
    return Fail(why, internal::Concat("controller.rate_hz must be > 0, got ", rate_hz));
  return true;
}

bool SensorOptions::IsValid(std::string* why) const {
  if (!(std::isfinite(encoder_counts_per_rev) && encoder_counts_per_rev >= 0))
    return Fail(why, internal::Concat("sensors.encoder_counts_per_rev must be >= 0, got ",
                                      encoder_counts_per_rev));
  if (!(std::isfinite(link_encoder_counts_per_rev) && link_encoder_counts_per_rev >= 0))
    return Fail(why, internal::Concat("sensors.link_encoder_counts_per_rev must be >= 0, got ",
                                      link_encoder_counts_per_rev));
  if (!(std::isfinite(link_scale_resolution_m) && link_scale_resolution_m >= 0))
    return Fail(why, internal::Concat("sensors.link_scale_resolution_m must be >= 0, got ",
                                      link_scale_resolution_m));
  if (!(std::isfinite(tracker_noise_m) && tracker_noise_m >= 0))
    return Fail(why,
                internal::Concat("sensors.tracker_noise_m must be >= 0, got ", tracker_noise_m));
  return true;
}

bool IntegrationOptions::IsValid(std::string* why) const {
  if (substeps < 1)
    return Fail(why, internal::Concat("integration.substeps must be >= 1, got ", substeps));
  return true;
}

bool SimulationOptions::IsValid(std::string* why) const {
  if (progress_interval < 1)
    return Fail(why, internal::Concat("progress_interval must be >= 1, got ", progress_interval));
  return nominal.IsValid(why) && controller.IsValid(why) && sensors.IsValid(why) &&
         integration.IsValid(why);
}

bool TaskOptions::IsValid(std::string* why) const {
  if (!std::isfinite(height_m)) return Fail(why, "task.height_m must be finite");
  if (!(std::isfinite(extension_start_m) && std::isfinite(extension_end_m)))
    return Fail(why, "task extensions must be finite");
  if (!(std::isfinite(still_s) && still_s >= 0))
    return Fail(why, internal::Concat("task.still_s must be >= 0, got ", still_s));
  if (!PositiveFinite(move_s))
    return Fail(why, internal::Concat("task.move_s must be > 0, got ", move_s));
  if (!(std::isfinite(dwell_s) && dwell_s >= 0))
    return Fail(why, internal::Concat("task.dwell_s must be >= 0, got ", dwell_s));
  return true;
}

bool ExcitationOptions::IsValid(std::string* why) const {
  if (joint < 1 || joint > kNumJoints)
    return Fail(why, internal::Concat("excitation.joint must be in 1..6, got ", joint));
  if (!(std::isfinite(amplitude) && amplitude >= 0))
    return Fail(why, internal::Concat("excitation.amplitude must be >= 0, got ", amplitude));
  if (!(PositiveFinite(f_min_hz) && f_max_hz > f_min_hz && std::isfinite(f_max_hz)))
    return Fail(why, internal::Concat("excitation needs 0 < f_min_hz < f_max_hz, got ", f_min_hz,
                                      ", ", f_max_hz));
  if (!PositiveFinite(duration_s))
    return Fail(why, internal::Concat("excitation.duration_s must be > 0, got ", duration_s));
  if (!(std::isfinite(ramp_s) && ramp_s >= 0 && 2 * ramp_s <= duration_s))
    return Fail(why,
                internal::Concat("excitation.ramp_s must be in [0, duration_s / 2], got ", ramp_s));
  if (multisine_components < 1)
    return Fail(why, internal::Concat("excitation.multisine_components must be >= 1, got ",
                                      multisine_components));
  return true;
}

RobotParameters NominalParameters(const RobotParameters& plant, const NominalModelOptions& o) {
  std::string why;
  ILC_CHECK_ARGUMENT(o.IsValid(&why), why);
  RobotParameters p = plant;
  Inertia& in = p.inertia;
  in.carriage_mass *= o.inertia_scale;
  for (BodyInertia* b :
       {&in.link2, &in.link3, &in.link4, &in.upper_arm, &in.forearm, &in.hand, &in.payload}) {
    b->mass *= o.inertia_scale;
    b->izz *= o.inertia_scale;
  }
  for (DriveParameters& d : p.drives) {
    d.kr1 *= o.stiffness_scale;
    d.kr2 *= o.stiffness_scale;
    d.fmc = d.flc = 0.0;
  }
  return p;
}

namespace {

// Sets the reference of the arm coordinate from a wrist-extension profile.
void ArmFromExtension(const RobotModel& model, const SampledMotion& e, int coordinate,
                      Reference& ref) {
  const double two_a = 2.0 * model.parameters().geometry.arm_link_length;
  for (Eigen::Index k = 0; k < ref.samples(); ++k) {
    const double ek = e.position(std::min(k, e.position.size() - 1));
    const double vk = k < e.velocity.size() ? e.velocity(k) : 0.0;
    const double ak = k < e.acceleration.size() ? e.acceleration(k) : 0.0;
    const double b = ArmAngleForExtension(model, ek);
    const double sb = std::sin(b), cb = std::cos(b);
    const double bd = -vk / (two_a * sb);
    ref.q(k, coordinate) = b;
    ref.qd(k, coordinate) = bd;
    ref.qdd(k, coordinate) = -(ak + two_a * cb * bd * bd) / (two_a * sb);
  }
}

void CheckHeight(const RobotModel& model, double height) {
  const Geometry& g = model.parameters().geometry;
  ILC_CHECK_ARGUMENT(
      height >= g.base_height - 1e-12 && height <= g.base_height + 2 * g.lift_max + 1e-12,
      "task height ", height, " m outside [", g.base_height, ", ", g.base_height + 2 * g.lift_max,
      "] m");
}

Reference PostureReference(const RobotModel& model, Eigen::Index n, double height, double rate_hz) {
  Reference ref;
  ref.q = Eigen::MatrixXd::Zero(n, 8);
  ref.qd = Eigen::MatrixXd::Zero(n, 8);
  ref.qdd = Eigen::MatrixXd::Zero(n, 8);
  ref.sample_time = 1.0 / rate_hz;
  const double lift = height - model.parameters().geometry.base_height;
  ref.q.col(kZ3).setConstant(0.5 * lift);
  ref.q.col(kZ4).setConstant(0.5 * lift);
  return ref;
}

}  // namespace

Reference BuildTaskReference(const RobotModel& model, const TaskOptions& o, double rate_hz) {
  std::string why;
  ILC_CHECK_ARGUMENT(o.IsValid(&why), "BuildTaskReference: ", why);
  CheckHeight(model, o.height_m);
  Motion e(o.extension_start_m);
  e.Hold(o.still_s)
      .Quintic(o.extension_end_m, o.move_s)
      .Hold(o.dwell_s)
      .Quintic(o.extension_start_m, o.move_s)
      .Hold(o.still_s);
  const SampledMotion s = e.Sample(rate_hz);
  Reference ref = PostureReference(model, s.time.size(), o.height_m, rate_hz);
  const bool j6 = o.kind == TaskKind::kJoint6;
  ref.tracked_hand = j6 ? 6 : 5;
  ArmFromExtension(model, s, j6 ? kB6 : kB5, ref);
  ref.q.col(j6 ? kB5 : kB6).setConstant(ArmAngleForExtension(model, o.extension_start_m));
  return ref;
}

Reference BuildExcitationReference(const RobotModel& model, const ExcitationOptions& o,
                                   double rate_hz) {
  std::string why;
  ILC_CHECK_ARGUMENT(o.IsValid(&why), "BuildExcitationReference: ", why);
  CheckHeight(model, o.height_m);
  const Eigen::Index n = static_cast<Eigen::Index>(std::floor(o.duration_s * rate_hz + 1e-9)) + 1;
  Reference ref = PostureReference(model, n, o.height_m, rate_hz);
  ref.q.col(kB5).setConstant(ArmAngleForExtension(model, -1.0));
  ref.q.col(kB6).setConstant(ArmAngleForExtension(model, o.extension_m));
  const int c = kJointCoordinate[o.joint - 1];
  // Signal and its first two derivatives, analytically.
  const double T = o.duration_s, h = 1.0 / rate_hz;
  std::vector<double> f, phase;
  if (o.signal == ExcitationOptions::Signal::kMultisine) {
    const int m = o.multisine_components;
    for (int i = 0; i < m; ++i) {
      const double fi =
          m == 1 ? o.f_min_hz : o.f_min_hz * std::pow(o.f_max_hz / o.f_min_hz, double(i) / (m - 1));
      f.push_back(fi);
      phase.push_back(-M_PI * i * (i + 1) / m);  // Schroeder
    }
  }
  const double scale = o.signal == ExcitationOptions::Signal::kMultisine
                           ? o.amplitude / std::sqrt(0.5 * f.size()) / std::sqrt(2.0)
                           : o.amplitude;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = k * h;
    double x = 0, xd = 0, xdd = 0;
    if (o.signal == ExcitationOptions::Signal::kChirp) {
      // Logarithmic sweep: phase = 2 pi f0 T / ln(r) (r^(t/T) - 1), r = f1 / f0.
      const double r = o.f_max_hz / o.f_min_hz, lr = std::log(r);
      const double fi = o.f_min_hz * std::pow(r, t / T);
      const double ph = 2 * M_PI * o.f_min_hz * T / lr * (std::pow(r, t / T) - 1);
      const double w = 2 * M_PI * fi, wd = w * lr / T;
      x = std::sin(ph);
      xd = w * std::cos(ph);
      xdd = wd * std::cos(ph) - w * w * std::sin(ph);
    } else {
      for (std::size_t i = 0; i < f.size(); ++i) {
        const double w = 2 * M_PI * f[i];
        x += std::sin(w * t + phase[i]);
        xd += w * std::cos(w * t + phase[i]);
        xdd -= w * w * std::sin(w * t + phase[i]);
      }
    }
    // Raised-cosine envelope in and out.
    double g = 1, gd = 0, gdd = 0;
    const double tr = o.ramp_s;
    if (tr > 0 && (t < tr || t > T - tr)) {
      const double tau = t < tr ? t : T - t, sgn = t < tr ? 1.0 : -1.0;
      g = 0.5 * (1 - std::cos(M_PI * tau / tr));
      gd = sgn * 0.5 * M_PI / tr * std::sin(M_PI * tau / tr);
      gdd = 0.5 * (M_PI / tr) * (M_PI / tr) * std::cos(M_PI * tau / tr);
    }
    ref.q(k, c) += scale * g * x;
    ref.qd(k, c) = scale * (gd * x + g * xd);
    ref.qdd(k, c) = scale * (gdd * x + 2 * gd * xd + g * xdd);
  }
  return ref;
}

SimulationResult Simulate(const RobotParameters& parameters, const Reference& ref,
                          const SimulationOptions& options, const SimulationInputs& inputs) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "Simulate: ", why);
  const Eigen::Index n = ref.samples();
  ILC_CHECK_ARGUMENT(n >= 2 && ref.q.cols() == 8 && ref.qd.rows() == n && ref.qd.cols() == 8 &&
                         ref.qdd.rows() == n && ref.qdd.cols() == 8,
                     "Simulate: reference must be N x 8 (N >= 2) for q, qd, qdd, got ",
                     ref.q.rows(), "x", ref.q.cols(), ", ", ref.qd.rows(), "x", ref.qd.cols(), ", ",
                     ref.qdd.rows(), "x", ref.qdd.cols());
  ILC_CHECK_ARGUMENT(ref.tracked_hand == 5 || ref.tracked_hand == 6,
                     "Simulate: tracked_hand must be 5 or 6, got ", ref.tracked_hand);
  const double T = 1.0 / options.controller.rate_hz;
  ILC_CHECK_ARGUMENT(std::abs(ref.sample_time - T) <= 1e-9 * T, "Simulate: reference sampled at ",
                     ref.sample_time, " s, the controller runs at ", T, " s");
  const Eigen::VectorXd* corrections[2] = {&inputs.joint1_correction, &inputs.joint2_correction};
  for (int j = 0; j < 2; ++j) {
    ILC_CHECK_ARGUMENT(corrections[j]->size() == 0 || corrections[j]->size() == n,
                       "Simulate: joint ", j + 1, " correction has ", corrections[j]->size(),
                       " samples, expected 0 or ", n);
  }
  const auto wall_start = std::chrono::steady_clock::now();

  const RobotModel plant(parameters, options.payload);
  const RobotModel nominal(NominalParameters(parameters, options.nominal), options.payload);
  std::array<EquivalentDrive, kNumJoints> eq;
  for (int j = 0; j < kNumJoints; ++j) eq[j] = MakeEquivalentDrive(nominal.parameters().drives[j]);

  // Offline: feedforward, motor reference (eq. 19), its rate.
  Eigen::MatrixXd tau_ff(n, kNumJoints), q_mr(n, kNumJoints), q_mr_rate(n, kNumJoints);
  Eigen::MatrixXd load_inertia(n, 2);  // nominal M_cc of Joints 1 and 2 along q_ld
  {
    RobotData data;
    std::array<double, kNumJoints> y{};  // filter states of (J_l s^2 + d_l s) / (d_req s + k_req)
    for (Eigen::Index k = 0; k < n; ++k) {
      const Vector8 q = ref.q.row(k).transpose(), qd = ref.qd.row(k).transpose(),
                    qdd = ref.qdd.row(k).transpose();
      const Vector8 tau = RigidInverseDynamics(nominal, q, qd, qdd, data);
      const Vector8 g = data.g;  // static part at q (gravity)
      for (int j = 0; j < kNumJoints; ++j) {
        const int c = kJointCoordinate[j];
        const EquivalentDrive& d = eq[j];
        const double jl = data.M(c, c);
        if (j < 2) load_inertia(k, j) = jl;
        tau_ff(k, j) =
            d.j_eq * d.n_eq * qdd(c) + d.d_eq * d.n_eq * qd(c) + (tau(c) + d.dl * qd(c)) / d.n_eq;
        const double u = jl * qdd(c) + d.dl * qd(c);
        if (k == 0) {
          y[j] = u / d.k_req;
        } else if (d.d_req > 0) {
          const double a = std::exp(-d.k_req * T / d.d_req);
          y[j] = a * y[j] + (1 - a) * u / d.k_req;
        } else {
          y[j] = u / d.k_req;
        }
        q_mr(k, j) = d.n_eq * (q(c) + y[j] + g(c) / d.k_req);
      }
    }
    for (int j = 0; j < 2; ++j) {
      if (corrections[j]->size() != n) continue;
      q_mr.col(j) += *corrections[j];
      if (options.controller.correction_feedforward) {
        AddCorrectionFeedforward(eq[j], load_inertia.col(j), *corrections[j], T, tau_ff.col(j));
      }
    }
    for (Eigen::Index k = 0; k < n; ++k) {
      const Eigen::Index a = std::max<Eigen::Index>(k - 1, 0),
                         b = std::min<Eigen::Index>(k + 1, n - 1);
      q_mr_rate.row(k) = (q_mr.row(b) - q_mr.row(a)) / (T * static_cast<double>(b - a));
    }
  }

  // Gains from the nominal model at the start posture.
  std::array<double, kNumJoints> kv{}, wi{}, kp{};
  {
    RobotData data;
    ComputeMassMatrix(nominal, ref.q.row(0).transpose(), data);
    for (int j = 0; j < kNumJoints; ++j) {
      const int c = kJointCoordinate[j];
      const double jt = eq[j].j_eq + data.M(c, c) / (eq[j].n_eq * eq[j].n_eq);
      const double wv = 2 * M_PI * options.controller.velocity_bandwidth_hz[j];
      kv[j] = jt * wv;
      wi[j] = wv / 4;
      kp[j] = 2 * M_PI * options.controller.position_bandwidth_hz[j];
    }
  }

  // Initial state at rest; integrators hold the plant's static torque.
  Vector6 u_hold;
  PlantState x = EquilibriumState(plant, ref.q.row(0).transpose(), &u_hold);
  const double res = options.sensors.encoder_counts_per_rev > 0
                         ? 2 * M_PI / options.sensors.encoder_counts_per_rev
                         : 0.0;
  auto quantise = [](double v, double step) { return step > 0 ? std::round(v / step) * step : v; };
  auto encode = [&](double angle) { return quantise(angle, res); };
  const double link_rotary = options.sensors.link_encoder_counts_per_rev > 0
                                 ? 2 * M_PI / options.sensors.link_encoder_counts_per_rev
                                 : 0.0;
  const double link_linear = options.sensors.link_scale_resolution_m;
  std::array<double, kNumJoints> integ{}, prev{};
  for (int j = 0; j < kNumJoints; ++j) {
    integ[j] = (u_hold(j) - tau_ff(0, j)) / (kv[j] * wi[j]);
    prev[j] = encode(x(16 + j)) - T * q_mr_rate(0, j);
  }

  SimulationResult r;
  r.tracked_hand = ref.tracked_hand;
  r.time = Eigen::VectorXd::LinSpaced(n, 0.0, T * static_cast<double>(n - 1));
  r.q.resize(n, 8);
  r.motor_position.resize(n, 6);
  r.encoder.resize(n, 6);
  r.link_encoder.resize(n, 6);
  r.motor_torque.resize(n, 6);
  r.motor_reference = q_mr;
  r.load_reference = ref.q;
  r.tip.resize(n, 2);
  r.base.resize(n, 2);
  r.tip_reference.resize(n, 2);
  r.base_reference.resize(n, 2);
  const Point tip_point = ref.tracked_hand == 6 ? Point::kTrackerTip6 : Point::kTrackerTip5;
  const Point base_point = ref.tracked_hand == 6 ? Point::kTrackerBase6 : Point::kTrackerBase5;
  std::mt19937_64 rng(options.sensors.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double sigma = options.sensors.tracker_noise_m;
  Eigen::MatrixXd tip_true(n, 2), base_true(n, 2);
  PlantWorkspace w;
  const double h = T / options.integration.substeps;
  Vector6 u;
  for (Eigen::Index k = 0; k < n; ++k) {
    const Vector8 q = LoadPosition(x);
    r.q.row(k) = q.transpose();
    for (int j = 0; j < kNumJoints; ++j) {
      const int c = kJointCoordinate[static_cast<std::size_t>(j)];
      const bool prismatic = c == kX1 || c == kZ3 || c == kZ4;
      r.link_encoder(k, j) = quantise(q(c), prismatic ? link_linear : link_rotary);
    }
    r.motor_position.row(k) = MotorPosition(x).transpose();
    const Vector8 qref = ref.q.row(k).transpose();
    r.tip_reference.row(k) = PointPosition(plant, tip_point, qref).transpose();
    r.base_reference.row(k) = PointPosition(plant, base_point, qref).transpose();
    Eigen::Vector2d tip = PointPosition(plant, tip_point, q),
                    base = PointPosition(plant, base_point, q);
    tip_true.row(k) = tip.transpose();
    base_true.row(k) = base.transpose();
    if (sigma > 0) {
      for (int i = 0; i < 2; ++i) tip(i) += sigma * noise(rng);
      for (int i = 0; i < 2; ++i) base(i) += sigma * noise(rng);
    }
    r.tip.row(k) = tip.transpose();
    r.base.row(k) = base.transpose();
    for (int j = 0; j < kNumJoints; ++j) {
      const double qm = encode(x(16 + j));
      r.encoder(k, j) = qm;
      const double vm = (qm - prev[j]) / T;
      prev[j] = qm;
      const double ev = kp[j] * (q_mr(k, j) - qm) + q_mr_rate(k, j) - vm;
      u(j) = tau_ff(k, j) + kv[j] * (ev + wi[j] * integ[j]);
      integ[j] += ev * T;
    }
    r.motor_torque.row(k) = u.transpose();
    if (k + 1 < n) {
      const double t_k = T * static_cast<double>(k);
      try {
        for (int s = 0; s < options.integration.substeps; ++s) StepRk4(plant, u, h, x, w);
      } catch (const std::invalid_argument&) {
        // A mass matrix that is no longer positive definite: the state ran away.
        throw ComputationError(
            DivergenceMessage(parameters, plant, ref.q.row(0).transpose(), t_k, h));
      }
      if (!(x.cwiseAbs().maxCoeff() <= kDivergedState)) {
        throw ComputationError(
            DivergenceMessage(parameters, plant, ref.q.row(0).transpose(), t_k, h));
      }
    }
    if (options.progress && ((k + 1) % options.progress_interval == 0 || k + 1 == n))
      options.progress(k + 1, n);
  }
  r.phi_e = AngleError(r.tip_reference, r.base_reference, r.tip, r.base);
  Eigen::MatrixXd o_j2 = Eigen::MatrixXd::Zero(n, 2);
  o_j2.col(0) = ref.q.col(kX1);
  r.delta_prime = OffsetError(r.tip, r.tip_reference, r.phi_e, o_j2);
  r.tip_x_error = r.tip_reference.col(0) - r.tip.col(0);
  r.phi_e_true = AngleError(r.tip_reference, r.base_reference, tip_true, base_true);
  r.delta_prime_true = OffsetError(tip_true, r.tip_reference, r.phi_e_true, o_j2);
  r.tip_x_error_true = r.tip_reference.col(0) - tip_true.col(0);
  r.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  r.real_time_factor = r.wall_time_s > 0 ? r.time(n - 1) / r.wall_time_s : 0.0;
  return r;
}

}  // namespace ilc::robot
