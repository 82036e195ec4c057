#pragma once
// Multibody model of the LCD substrate transfer robot: a planar (X, Y, yaw)
// tree with vertical lift dynamics over the 8 load-side coordinates q of
// robot/parameters.h (docs/robot.md, Coordinates to Torsion of the vertical links).
//
// Kinematics. Every body's centre of mass (and every tracked point) is
//   p(q) = (x1, 0) + sum_k R(alpha_k . q) v_k,
// a sum of constant vectors v_k rotated by angles that are linear in q:
// th2 (Link 2), th2 + ph3 (Link 3), psi4 = th2 + ph3 + ph4 (Link 4 and the
// hands), psi4 + b (upper arms) and psi4 - b (forearms), b = b5 or b6.
// The belt-coupled arm puts the wrist at shoulder + R(psi4) (0, 2 a cos b),
// and the hand keeps Link 4's yaw. The exact Jacobian is then
// J = [e_x | sum_k S R(.) v_k alpha_k^T] with S the 90-degree rotation,
// and J' q' = -sum_k (alpha_k . q')^2 R(.) v_k, so
//   M(q) = sum_b m_b J_b^T J_b + I_b w_b w_b^T + m_b u_b u_b^T      (8 x 8)
//   c(q, q') = sum_b m_b J_b^T (J_b' q')                             (8)
// (w_b the constant yaw Jacobian, u_b the vertical one) is the exact
// Lagrangian dynamics M q'' + c + g + dV/dq = Q of paper eq. (7), so the
// total energy is conserved up to the integrator's error.
//
// Potential: gravity on the lifted bodies and the torsion springs of
// docs/robot.md, Torsion of the vertical links; because k_t3 depends on z3, the spring also pushes on
// z3: dV/dz3 = -1/2 k3 l0 / (l0 + z3)^2 ph3^2 (and likewise z4).
//
// Model/data split: RobotModel is immutable (parameters and the
// precomputed kinematic terms); RobotData is the preallocated workspace
// the free functions fill. Nothing here allocates after construction.

#include <Eigen/Dense>
#include <array>
#include <vector>

#include "ilc/robot/parameters.h"

namespace ilc::robot {

/// The planar points the model can evaluate besides the centres of mass.
enum class Point {
  kWrist5,
  kWrist6,
  kTrackerBase5,  ///< Joint 5 hand, wrist + (0, tracker_base_offset)
  kTrackerTip5,
  kTrackerBase6,  ///< Joint 6 hand
  kTrackerTip6,
  kJoint3Axis,  ///< O3 = O_J2 + R(th2) c3
  kJoint4Axis,  ///< O4 = O3 + R(th2 + ph3) c4
};

/// Immutable robot model: parameters plus the kinematic terms derived from
/// them. Build once per parameter set.
class RobotModel {
 public:
  /// @param payload  true puts the payload on the hand given by
  ///                 parameters.payload_hand.
  /// @throws std::invalid_argument if !parameters.IsValid().
  explicit RobotModel(const RobotParameters& parameters, bool payload = true);

  const RobotParameters& parameters() const { return parameters_; }
  bool payload() const { return payload_; }

  /// The kinematic terms derived from the parameters, read by the free
  /// functions of this header (mass matrix, forces, positions).
  static constexpr int kNumAngles = 7;
  struct Term {
    int angle;  ///< index into the angle table
    Eigen::Vector2d v;
  };
  struct Body {
    double mass = 0.0, izz = 0.0;
    Vector8 yaw;       ///< w_b: yaw = w_b . q
    Vector8 vertical;  ///< u_b: height = u_b . q (+ const)
    std::vector<Term> terms;
  };
  struct Entry {
    int row, col;
    double value;
  };
  struct Layout {
    /// Angle k = angle_coefficients[k] . q.
    std::array<Vector8, kNumAngles> angle_coefficients;
    std::vector<Body> bodies;
    std::array<std::vector<Term>, 8> points;  ///< indexed by Point
    // Mass-weighted sums over the bodies, with v_bk the vector of body b on
    // angle k: P_kl = sum m_b v_bk . v_bl, Q_kl = sum m_b v_bk^T S v_bl,
    // V_k = sum m_b v_bk. Then sum_b m_b J_b^T J_b = A^T W(q) A with
    // A = [e_x1^T; alpha_1^T .. alpha_7^T] and W_kl = cos(th_l - th_k) P_kl +
    // sin(th_l - th_k) Q_kl (see model.cpp).
    Eigen::Matrix<double, kNumAngles, kNumAngles> P, Q;
    std::array<Eigen::Vector2d, kNumAngles> V;
    double total_mass = 0.0;
    Matrix8 A;
    std::vector<Entry> A_entries;  ///< non-zeros of A
    Matrix8 constant_mass;  ///< sum I_b w_b w_b^T + m_b u_b u_b^T
    Vector8 gravity_force;  ///< sum m_b g u_b
  };
  const Layout& layout() const { return layout_; }

 private:
  RobotParameters parameters_;
  bool payload_;
  Layout layout_;
};

/// Preallocated workspace.
struct RobotData {
  std::array<double, RobotModel::kNumAngles> cos_angle{}, sin_angle{}, rate{};
  Matrix8 M = Matrix8::Zero();  ///< mass matrix
  Vector8 c = Vector8::Zero();  ///< Coriolis/centrifugal forces
  Vector8 g = Vector8::Zero();  ///< gravity + spring forces dV/dq (torsion only)
  Matrix8 L = Matrix8::Zero();  ///< Cholesky factor of M (lower)
  Matrix8 W = Matrix8::Zero();
  Matrix8 WA = Matrix8::Zero();
  Vector8 h = Vector8::Zero();
};

/// Torsional stiffnesses k_t3(z3), k_t4(z4), N m/rad (docs/robot.md, Torsion of the vertical links).
Eigen::Vector2d TorsionStiffness(const RobotModel& model, const Vector8& q);

/// Fills data.M (and the angle tables) at q.
void ComputeMassMatrix(const RobotModel& model, const Vector8& q, RobotData& data);

/// Fills data.M, data.c (Coriolis/centrifugal) and data.g (gravity plus
/// torsion-spring forces, i.e. dV/dq) at (q, q'). Torsion damping is not
/// included (see TorsionDamping).
void ComputeDynamics(const RobotModel& model, const Vector8& q, const Vector8& qd,
                     RobotData& data);

/// Torsion damping forces d3 ph3', d4 ph4' placed in an 8-vector.
Vector8 TorsionDamping(const RobotModel& model, const Vector8& qd);

/// Load-side forward dynamics: q'' = M^-1 (Q - c - g - damping), with Q the
/// generalized forces of the drives (8, zero on ph3/ph4), solved with a
/// Cholesky factorisation of M (data.L).
Vector8 ForwardDynamics(const RobotModel& model, const Vector8& q, const Vector8& qd,
                        const Vector8& Q, RobotData& data);

/// Solves M x = b for symmetric positive definite M (8 x 8) in place,
/// leaving the lower Cholesky factor in L.
/// @throws std::invalid_argument if M is not positive definite.
void CholeskySolveInPlace(const Matrix8& M, Matrix8& L, Vector8& b);

/// Rigid-model inverse dynamics (paper section III-C, fig. 7 feedforward):
/// the generalized forces M q'' + c + g that realise (q, q', q'') with the
/// torsion coordinates held at ph3 = ph4 = 0 and their rates zero. Returns
/// the 8-vector; the entries at ph3/ph4 are the reaction torques of the
/// columns.
Vector8 RigidInverseDynamics(const RobotModel& model, const Vector8& q, const Vector8& qd,
                             const Vector8& qdd, RobotData& data);

/// Kinetic energy 1/2 q'^T M q' and potential energy (gravity relative to
/// z = 0 plus torsion springs), J.
double KineticEnergy(const RobotModel& model, const Vector8& q, const Vector8& qd,
                     RobotData& data);
double PotentialEnergy(const RobotModel& model, const Vector8& q);

/// World X-Y position of the centre of mass of model.bodies[body] and its
/// yaw (rad) at q; for checks of the mass matrix.
Eigen::Vector2d BodyPosition(const RobotModel& model, std::size_t body, const Vector8& q);

/// World X-Y position of `point` at q, m.
Eigen::Vector2d PointPosition(const RobotModel& model, Point point, const Vector8& q);
/// Wrist extension e = 2 a cos(b) -> arm angle b in [0, pi] (and back).
/// @throws std::invalid_argument if |e| > 2 a.
double ArmAngleForExtension(const RobotModel& model, double extension);
double ExtensionForArmAngle(const RobotModel& model, double b);

/// Undamped natural frequencies (Hz, ascending) of the load-side model
/// linearised at q with every motor locked: stiffness diag(k_req of each
/// drive at its coordinate, k_t3, k_t4) (intermediate stages folded in by
/// eq. 4) against M(q). With gravity held by the drives.
Vector8 LockedMotorModesHz(const RobotModel& model, const Vector8& q);

/// The first torsional resonance, Hz: of the modes of LockedMotorModesHz,
/// the lowest whose mode shape is dominated by the twist (more than half
/// of its strain energy in the torsion springs).
double TorsionalModeHz(const RobotModel& model, const Vector8& q);

}  // namespace ilc::robot
