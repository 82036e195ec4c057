#pragma once
// Parameters of the LCD substrate transfer robot (described in
// docs/robot.md, Coordinates to Friction; paper: Tsai et al.,
// "Iterative Learning Control for Vibration Reduction in Industrial Robots
// with Link Flexibility", section II).
//
// All values are SI: m, rad, kg, kg m^2, N, N m, s. The defaults are the
// starting values before calibration (docs/robot.md, Calibration); the calibrated values the toolkit ships
// are in data/robots/lcd_robot.yaml (read with LoadRobotParameters in
// robot/parameters_io.h), which documents each value and why it was chosen.

#include <array>
#include <string>

#include <Eigen/Core>

namespace ilc::robot {

/// Index of the 8 load-side generalized coordinates q (docs/robot.md, Coordinates).
enum Coordinate : int {
  kX1 = 0,   ///< Joint 1 carriage travel along world X, m
  kTh2 = 1,  ///< Joint 2 rotation of Link 2 about the vertical axis through O_J2 = (x1, 0), rad
  kPh3 = 2,  ///< twist of the cylindrical Joint 3 (torsion of Link 2), rad, passive
  kZ3 = 3,   ///< Joint 3 lift of Link 3 relative to Link 2, m
  kPh4 = 4,  ///< twist of the cylindrical Joint 4 (torsion of Link 3), rad, passive
  kZ4 = 5,   ///< Joint 4 lift of Link 4 relative to Link 3, m
  kB5 = 6,   ///< Joint 5 drive angle of the upper hand's arm, rad
  kB6 = 7,   ///< Joint 6 drive angle of the lower hand's arm, rad
};
inline constexpr int kNumCoordinates = 8;
/// Number of motors / actuated joints (Joints 1-6).
inline constexpr int kNumJoints = 6;
/// Load coordinate driven by joint j = 0..5 (Joints 1..6).
inline constexpr std::array<int, kNumJoints> kJointCoordinate = {kX1, kTh2, kZ3, kZ4, kB5, kB6};
/// Names of the 8 coordinates as used in logs and parameter files.
inline constexpr std::array<const char*, kNumCoordinates> kCoordinateNames = {
    "x1", "th2", "ph3", "z3", "ph4", "z4", "b5", "b6"};

using Vector8 = Eigen::Matrix<double, 8, 1>;
using Matrix8 = Eigen::Matrix<double, 8, 8>;
using Vector6 = Eigen::Matrix<double, 6, 1>;

/// Mass and planar rotational inertia of one rigid body.
struct BodyInertia {
  double mass = 0.0;  ///< kg
  double izz = 0.0;   ///< kg m^2 about the vertical axis through the centre of mass
};

/// Geometry (top view) in the frames of docs/robot.md, Coordinates and Geometry. All in m.
struct Geometry {
  Eigen::Vector2d c3{0.20, 0.0};  ///< Joint 3 axis from the Joint 2 axis, Link 2 frame
  Eigen::Vector2d c4{0.10, 0.0};  ///< Joint 4 axis from the Joint 3 axis, Link 3 frame
  Eigen::Vector2d s5{0.65, 0.0};  ///< Joint 5 (upper hand) shoulder on Link 4
  Eigen::Vector2d s6{-0.65, 0.0};  ///< Joint 6 (lower hand) shoulder on Link 4
  double arm_link_length = 1.0;   ///< a: upper arm and forearm length; wrist at 2 a cos(b)
  double hand_com_offset = 1.2;   ///< hand centre of mass at wrist + (0, this) in Link 4 frame
  double tracker_base_offset = 0.1;  ///< tracker base point at wrist + (0, this)
  double tracker_tip_offset = 2.3;   ///< tracker tip point at wrist + (0, this)
  double base_height = 1.6;        ///< hand height z_h = base_height + z3 + z4
  double upper_hand_height = 0.25;  ///< Joint 5 hand above z_h (not used by the planar model)
  double lift_max = 2.25;          ///< z3 and z4 range [0, lift_max]
};

/// Inertial data (docs/robot.md, Masses and inertias).
struct Inertia {
  double carriage_mass = 1500.0;  ///< Link 1, kg (translates only)
  BodyInertia link2{700.0, 60.0};
  BodyInertia link3{400.0, 30.0};
  BodyInertia link4{300.0, 25.0};
  BodyInertia upper_arm{40.0, 4.0};  ///< each arm, centre of mass mid-link
  BodyInertia forearm{30.0, 3.0};    ///< each arm, centre of mass mid-link
  BodyInertia hand{35.0, 18.0};      ///< each arm, centre of mass at wrist + hand_com_offset
  BodyInertia payload{22.0, 16.2};   ///< 7.5G glass substrate on the Joint 6 hand
  double payload_com_offset = 1.2;   ///< payload centre of mass at wrist + (0, this), m
  double gravity = 9.81;             ///< m/s^2
};

/// Torsion of the two cylindrical joints (docs/robot.md, Torsion of the vertical links):
/// k_t3(z3) = k3 l0 / (l0 + z3), k_t4(z4) = k4 l0 / (l0 + z4), generalized
/// forces -k_t3 ph3 - d3 ph3' and -k_t4 ph4 - d4 ph4'.
struct Torsion {
  double k3 = 2.8e6;  ///< N m/rad
  double k4 = 1.9e6;  ///< N m/rad
  double l0 = 1.0;    ///< m
  double d3 = 1.0e3;  ///< N m s/rad
  double d4 = 1.0e3;  ///< N m s/rad
};

/// One two-stage elastic drive (paper eqs. 1-3; see plant.h for how the
/// intermediate inertia is treated). "Load units" are m for
/// the prismatic Joints 1, 3, 4 and rad otherwise; n2 then has units rad/m
/// and k_r2, d_r2, the load-side friction and damping are in N/m, N s/m, N.
struct DriveParameters {
  double n1 = 10.0;   ///< first gear ratio (motor rad per intermediate rad)
  double n2 = 25.0;   ///< second gear ratio (intermediate rad per load unit)
  double jm = 4e-3;   ///< motor inertia, kg m^2
  double ji = 1e-3;   ///< intermediate inertia, kg m^2
  double dm = 0.0;    ///< motor viscous damping, N m s/rad
  double di = 0.0;    ///< intermediate viscous damping, N m s/rad
  double dl = 0.0;    ///< load-side viscous damping, load units
  double kr1 = 1e4;   ///< first-stage stiffness, N m/rad
  double dr1 = 1.0;   ///< first-stage damping, N m s/rad
  double kr2 = 1e7;   ///< second-stage stiffness, load units
  double dr2 = 1e3;   ///< second-stage damping, load units
  double fmc = 0.0;   ///< motor Coulomb friction, N m
  double flc = 0.0;   ///< load-side Coulomb friction, load units (N or N m)
};

/// Everything that defines the plant.
struct RobotParameters {
  Geometry geometry;
  Inertia inertia;
  Torsion torsion;
  std::array<DriveParameters, kNumJoints> drives;
  /// Coulomb friction f sgn(v) is modelled as f v / sqrt(v^2 + v_s^2) with
  /// v_s = coulomb_velocity_scale on the motor side (rad/s) and the same
  /// scale divided by N1 N2 on the load side.
  double coulomb_velocity_scale = 0.5;  ///< motor rad/s
  /// Which hand carries the payload: 5 or 6 (0: none regardless of the
  /// task's payload switch).
  int payload_hand = 6;

  /// False with a message naming the field and the violated condition
  /// (masses and inertias > 0, stiffnesses > 0, gear ratios != 0, damping
  /// and friction >= 0, all finite).
  bool IsValid(std::string* why) const;
};

}  // namespace ilc::robot
