#pragma once
// Point-to-point motion profiles and multi-segment motions.
//
// A Motion is a scalar position profile q(t) built from consecutive
// segments, each starting where the previous one ended:
//  - Hold(duration): q stays constant (still or dwell);
//  - Quintic(target, duration): the minimum-jerk polynomial
//      q(t) = q0 + D (10 s^3 - 15 s^4 + 6 s^5),  s = t / T,  D = target - q0,
//    zero velocity and acceleration at both ends. Its peak velocity is
//    15/8 D/T (at s = 1/2), its peak acceleration 10/sqrt(3) D/T^2 (at
//    s = 1/2 -+ sqrt(3)/6) and its peak jerk 60 D/T^3 (at s = 0 and 1);
//  - JerkLimited(target, limits): the time-optimal 7-segment profile with
//    |v| <= max_velocity, |a| <= max_acceleration, |j| <= max_jerk, zero
//    velocity and acceleration at both ends. Jerk is piecewise constant
//    (+j, 0, -j, 0, -j, 0, +j); when the distance is too short to reach a
//    limit, the corresponding constant phase vanishes.
// Position, velocity, acceleration and jerk are continuous at segment
// joins for quintic and jerk-limited segments (jerk is not: it jumps at the
// ends of every move).
//
// Units are those of the position (m or rad) and seconds.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace ilc {

/// Bounds of a jerk-limited move, in position units per s, s^2, s^3.
struct JerkLimits {
  double max_velocity = 1.0;
  double max_acceleration = 1.0;
  double max_jerk = 1.0;
  /// False with the field and the violated condition (all must be finite
  /// and > 0).
  bool IsValid(std::string* why) const;
};

/// Position, velocity, acceleration and jerk at one instant.
struct MotionPoint {
  double position = 0.0;
  double velocity = 0.0;
  double acceleration = 0.0;
  double jerk = 0.0;
};

/// Samples of a motion at t_k = k h, k = 0..N-1, each a column vector of
/// size N.
struct SampledMotion {
  Eigen::VectorXd time;          ///< s
  Eigen::VectorXd position;      ///< position unit
  Eigen::VectorXd velocity;      ///< unit/s
  Eigen::VectorXd acceleration;  ///< unit/s^2
  Eigen::VectorXd jerk;          ///< unit/s^3
};

/// A sequence of hold, quintic and jerk-limited segments.
/// Build with the chained methods, then Evaluate or Sample:
///   Motion m(-1.0);
///   m.Hold(0.5).Quintic(1.8, 1.4).Hold(1.0).Quintic(-1.0, 1.4).Hold(0.5);
class Motion {
 public:
  /// A motion that starts (and, until segments are added, stays) at
  /// `start`.
  explicit Motion(double start = 0.0);

  /// Adds a segment of constant position. @throws std::invalid_argument
  /// unless duration >= 0 and finite.
  Motion& Hold(double duration);
  /// Adds a minimum-jerk move to `target` in `duration` seconds.
  /// @throws std::invalid_argument unless duration > 0 and both finite.
  Motion& Quintic(double target, double duration);
  /// Adds the time-optimal jerk-limited move to `target`.
  /// @throws std::invalid_argument if !limits.IsValid() or target is not
  ///         finite.
  Motion& JerkLimited(double target, const JerkLimits& limits);

  double start_position() const { return start_; }
  /// Position at the end of the last segment.
  double end_position() const;
  /// Total duration, s.
  double duration() const;
  /// Number of segments added.
  std::size_t size() const { return segments_.size(); }
  /// Start time of segment i (s). @throws std::invalid_argument if out of range.
  double SegmentStart(std::size_t i) const;

  /// The profile at time t (s). Before 0 and after duration() the motion is
  /// at rest at its first or last position.
  MotionPoint Evaluate(double t) const;

  /// Samples at t_k = k / rate_hz for k = 0 .. floor(duration * rate + 1e-9)
  /// (so the last sample is at or just before the end), plus
  /// `extra_samples` more at rest after it.
  /// @throws std::invalid_argument unless rate_hz > 0 and extra_samples >= 0.
  SampledMotion Sample(double rate_hz, int extra_samples = 0) const;

 private:
  // One segment: piecewise-constant-jerk pieces from a start state. A hold
  // is one piece of zero jerk, a jerk-limited move up to seven; a quintic
  // move is flagged and evaluated as its polynomial.
  struct Piece {
    double duration;
    double jerk;
  };
  struct Segment {
    double start_time = 0.0;
    double duration = 0.0;
    double q0 = 0.0;
    double distance = 0.0;  // quintic only
    bool quintic = false;
    std::vector<Piece> pieces;  // hold and jerk-limited
    std::vector<MotionPoint> piece_start;
  };
  double start_;
  std::vector<Segment> segments_;
  void Append(Segment segment);
};

/// Duration (s) of the time-optimal jerk-limited move over |distance|.
/// @throws std::invalid_argument if !limits.IsValid().
double JerkLimitedDuration(double distance, const JerkLimits& limits);

}  // namespace ilc
