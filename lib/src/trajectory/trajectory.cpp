#include "ilc/core/trajectory.h"

#include <algorithm>
#include <cmath>

#include "ilc/core/errors.h"

namespace ilc {
namespace {

MotionPoint Advance(const MotionPoint& p, double jerk, double t) {
  MotionPoint out;
  out.jerk = jerk;
  out.acceleration = p.acceleration + jerk * t;
  out.velocity = p.velocity + p.acceleration * t + 0.5 * jerk * t * t;
  out.position =
      p.position + p.velocity * t + 0.5 * p.acceleration * t * t + jerk * t * t * t / 6.0;
  return out;
}

struct JerkPlan {
  double tj = 0.0;      // duration of each jerk phase
  double t_const = 0.0;  // constant-acceleration phase
  double t_cruise = 0.0;
};

// Accel-phase timing for a peak velocity vp (zero start and end acceleration).
void AccelPhase(double vp, const JerkLimits& l, double* tj, double* t_const) {
  if (vp * l.max_jerk >= l.max_acceleration * l.max_acceleration) {
    *tj = l.max_acceleration / l.max_jerk;
    *t_const = vp / l.max_acceleration - *tj;
  } else {
    *tj = std::sqrt(vp / l.max_jerk);
    *t_const = 0.0;
  }
}

JerkPlan PlanJerkLimited(double distance, const JerkLimits& l) {
  JerkPlan plan;
  const double d = std::abs(distance);
  if (d == 0.0) return plan;
  const double a = l.max_acceleration, j = l.max_jerk;
  double vp = l.max_velocity;
  AccelPhase(vp, l, &plan.tj, &plan.t_const);
  // Distance of the acceleration plus deceleration phases is vp * Ta.
  if (vp * (2.0 * plan.tj + plan.t_const) <= d) {
    plan.t_cruise = (d - vp * (2.0 * plan.tj + plan.t_const)) / vp;
    return plan;
  }
  // The velocity limit is not reached: find the peak velocity for d.
  const double r = a / j;
  vp = 0.5 * a * (-r + std::sqrt(r * r + 4.0 * d / a));
  if (vp * j < a * a) vp = std::pow(0.5 * d * std::sqrt(j), 2.0 / 3.0);
  AccelPhase(vp, l, &plan.tj, &plan.t_const);
  plan.t_cruise = 0.0;
  return plan;
}

}  // namespace

bool JerkLimits::IsValid(std::string* why) const {
  auto bad = [&](const char* field, double v) {
    if (std::isfinite(v) && v > 0.0) return false;
    if (why) *why = internal::Concat("JerkLimits.", field, " must be finite and > 0, got ", v);
    return true;
  };
  return !(bad("max_velocity", max_velocity) || bad("max_acceleration", max_acceleration) ||
           bad("max_jerk", max_jerk));
}

double JerkLimitedDuration(double distance, const JerkLimits& limits) {
  std::string why;
  ILC_CHECK_ARGUMENT(limits.IsValid(&why), why);
  const JerkPlan p = PlanJerkLimited(distance, limits);
  return 4.0 * p.tj + 2.0 * p.t_const + p.t_cruise;
}

Motion::Motion(double start) : start_(start) {
  ILC_CHECK_ARGUMENT(std::isfinite(start), "Motion: start position must be finite, got ", start);
}

double Motion::end_position() const {
  if (segments_.empty()) return start_;
  const Segment& s = segments_.back();
  if (s.quintic) return s.q0 + s.distance;
  const MotionPoint end = Advance(s.piece_start.back(), s.pieces.back().jerk, s.pieces.back().duration);
  return end.position;
}

double Motion::duration() const {
  return segments_.empty() ? 0.0 : segments_.back().start_time + segments_.back().duration;
}

double Motion::SegmentStart(std::size_t i) const {
  ILC_CHECK_ARGUMENT(i < segments_.size(), "Motion::SegmentStart: segment ", i,
                     " out of range, motion has ", segments_.size());
  return segments_[i].start_time;
}

void Motion::Append(Segment segment) {
  segment.start_time = duration();
  segment.q0 = end_position();
  if (!segment.quintic) {
    MotionPoint p;
    p.position = segment.q0;
    segment.piece_start.clear();
    for (const Piece& piece : segment.pieces) {
      segment.piece_start.push_back(p);
      p = Advance(p, piece.jerk, piece.duration);
    }
  }
  segments_.push_back(std::move(segment));
}

Motion& Motion::Hold(double duration) {
  ILC_CHECK_ARGUMENT(std::isfinite(duration) && duration >= 0.0,
                     "Motion::Hold: duration must be finite and >= 0 s, got ", duration);
  Segment s;
  s.duration = duration;
  s.pieces.push_back({duration, 0.0});
  Append(std::move(s));
  return *this;
}

Motion& Motion::Quintic(double target, double duration) {
  ILC_CHECK_ARGUMENT(std::isfinite(duration) && duration > 0.0,
                     "Motion::Quintic: duration must be finite and > 0 s, got ", duration);
  ILC_CHECK_ARGUMENT(std::isfinite(target), "Motion::Quintic: target must be finite, got ", target);
  Segment s;
  s.quintic = true;
  s.duration = duration;
  s.distance = target - end_position();
  Append(std::move(s));
  return *this;
}

Motion& Motion::JerkLimited(double target, const JerkLimits& limits) {
  std::string why;
  ILC_CHECK_ARGUMENT(limits.IsValid(&why), "Motion::JerkLimited: ", why);
  ILC_CHECK_ARGUMENT(std::isfinite(target), "Motion::JerkLimited: target must be finite, got ",
                     target);
  const double distance = target - end_position();
  const JerkPlan p = PlanJerkLimited(distance, limits);
  const double sign = distance >= 0.0 ? 1.0 : -1.0;
  const double j = sign * limits.max_jerk;
  Segment s;
  s.pieces = {{p.tj, j},      {p.t_const, 0.0}, {p.tj, -j}, {p.t_cruise, 0.0},
              {p.tj, -j},     {p.t_const, 0.0}, {p.tj, j}};
  s.duration = 4.0 * p.tj + 2.0 * p.t_const + p.t_cruise;
  Append(std::move(s));
  // Scale the jerk so the end lands on the target despite rounding in the
  // plan (position is linear in the jerk for fixed timing).
  Segment& added = segments_.back();
  const double reached = end_position() - added.q0;
  if (reached != 0.0 && distance != 0.0) {
    const double scale = distance / reached;
    for (Piece& piece : added.pieces) piece.jerk *= scale;
    MotionPoint pt;
    pt.position = added.q0;
    for (std::size_t i = 0; i < added.pieces.size(); ++i) {
      added.piece_start[i] = pt;
      pt = Advance(pt, added.pieces[i].jerk, added.pieces[i].duration);
    }
  }
  return *this;
}

MotionPoint Motion::Evaluate(double t) const {
  MotionPoint rest;
  if (segments_.empty() || t <= 0.0) {
    rest.position = start_;
    return rest;
  }
  if (t >= duration()) {
    rest.position = end_position();
    return rest;
  }
  auto it = std::upper_bound(segments_.begin(), segments_.end(), t,
                             [](double value, const Segment& s) { return value < s.start_time; });
  const Segment& s = *(it - 1);
  const double tau = t - s.start_time;
  if (s.quintic) {
    const double T = s.duration, D = s.distance;
    const double x = std::clamp(tau / T, 0.0, 1.0);
    const double x2 = x * x, x3 = x2 * x;
    MotionPoint p;
    p.position = s.q0 + D * x3 * (10.0 - 15.0 * x + 6.0 * x2);
    p.velocity = D / T * 30.0 * x2 * (1.0 - 2.0 * x + x2);
    p.acceleration = D / (T * T) * 60.0 * x * (1.0 - 3.0 * x + 2.0 * x2);
    p.jerk = D / (T * T * T) * 60.0 * (1.0 - 6.0 * x + 6.0 * x2);
    return p;
  }
  double start = 0.0;
  for (std::size_t i = 0; i < s.pieces.size(); ++i) {
    const double end = start + s.pieces[i].duration;
    if (tau < end || i + 1 == s.pieces.size()) {
      return Advance(s.piece_start[i], s.pieces[i].jerk, std::min(tau - start, s.pieces[i].duration));
    }
    start = end;
  }
  return rest;  // not reached
}

SampledMotion Motion::Sample(double rate_hz, int extra_samples) const {
  ILC_CHECK_ARGUMENT(std::isfinite(rate_hz) && rate_hz > 0.0,
                     "Motion::Sample: rate_hz must be finite and > 0, got ", rate_hz);
  ILC_CHECK_ARGUMENT(extra_samples >= 0, "Motion::Sample: extra_samples must be >= 0, got ",
                     extra_samples);
  const Eigen::Index n =
      static_cast<Eigen::Index>(std::floor(duration() * rate_hz + 1e-9)) + 1 + extra_samples;
  SampledMotion out;
  out.time.resize(n);
  out.position.resize(n);
  out.velocity.resize(n);
  out.acceleration.resize(n);
  out.jerk.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / rate_hz;
    const MotionPoint p = Evaluate(t);
    out.time(k) = t;
    out.position(k) = p.position;
    out.velocity(k) = p.velocity;
    out.acceleration(k) = p.acceleration;
    out.jerk(k) = p.jerk;
  }
  return out;
}

}  // namespace ilc
