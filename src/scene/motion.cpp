// SPDX-License-Identifier: MIT
#include "vkskin/scene/motion.hpp"

#include "vkskin/model/error.hpp"
#include "vkskin/scene/limits.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>

namespace vkskin::scene {

const char* ramp_name(Ramp ramp) {
  switch (ramp) {
    case Ramp::Linear: return "linear";
    case Ramp::Sine: return "sine";
    case Ramp::SmoothStep: return "smoothstep";
  }
  return "?";
}

const char* end_mode_name(EndMode end) {
  switch (end) {
    case EndMode::Stop: return "stop";
    case EndMode::Loop: return "loop";
    case EndMode::PingPong: return "pingpong";
  }
  return "?";
}

double ramp_shape(Ramp ramp, double x) {
  x = std::clamp(x, 0.0, 1.0);
  switch (ramp) {
    case Ramp::Linear: return x;
    case Ramp::Sine: return 0.5 * (1.0 - std::cos(std::numbers::pi * x));
    case Ramp::SmoothStep: return x * x * (3.0 - 2.0 * x);
  }
  return x;
}

double ramp_integral(Ramp ramp, double x) {
  x = std::clamp(x, 0.0, 1.0);
  switch (ramp) {
    case Ramp::Linear: return 0.5 * x * x;
    case Ramp::Sine: return 0.5 * x - std::sin(std::numbers::pi * x) / (2.0 * std::numbers::pi);
    case Ramp::SmoothStep: return x * x * x * (1.0 - 0.5 * x);
  }
  return 0.5 * x * x;
}

namespace {

std::string number_text(double d) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", d);
  return buf;
}

// SPEC 10 Limits: a finite x in [lo, hi], else an error naming the field.
void check_range(double x, double lo, double hi, const char* field, const char* unit) {
  if (std::isfinite(x) && x >= lo && x <= hi) return;
  throw Error(field, "must be a finite number in [" + number_text(lo) + ", " + number_text(hi) + "] " + unit + ", got " +
                         number_text(x));
}

}  // namespace

MotionProfile make_motion_profile(const SpeedSpec& speed, EndMode end, double start, double path_length) {
  check_range(speed.cruise, kMinCruise, kMaxCruise, "speed.cruise", "m/s");
  check_range(speed.ease_in, 0.0, kMaxDuration, "speed.ease_in", "s");
  check_range(speed.ease_out, 0.0, kMaxDuration, "speed.ease_out", "s");
  check_range(start, 0.0, kMaxDuration, "start", "s");
  check_range(path_length, kMinPathLength, kMaxPathLength, "path length", "m");
  MotionProfile p;
  p.length = path_length;
  p.start = start;
  p.cruise = speed.cruise;
  p.ease_in = speed.ease_in;
  p.ramp = speed.ramp;
  p.end = end;
  if (end != EndMode::Stop) {
    p.end_time = std::numeric_limits<double>::infinity();
    return p;
  }
  p.ease_out = speed.ease_out;
  const double ramps = 0.5 * p.cruise * (p.ease_in + p.ease_out);
  if (ramps > path_length) {
    p.cruise = 2.0 * path_length / (p.ease_in + p.ease_out);
    p.cruise_lowered = true;
    p.cruise_time = 0.0;
  } else {
    p.cruise_time = (path_length - ramps) / p.cruise;
  }
  p.end_time = start + p.ease_in + p.cruise_time + p.ease_out;
  return p;
}

MotionStage motion_stage(const MotionProfile& p, double t) {
  const double tau = t - p.start;
  if (!(tau > 0.0)) return MotionStage::Waiting;
  if (tau < p.ease_in) return MotionStage::RampIn;
  if (p.end != EndMode::Stop || tau < p.ease_in + p.cruise_time) return MotionStage::Cruise;
  if (tau < p.ease_in + p.cruise_time + p.ease_out) return MotionStage::RampOut;
  return MotionStage::Arrived;
}

MotionSample sample_motion(const MotionProfile& p, double t) {
  MotionSample m;
  const double tau = t - p.start;
  const MotionStage stage = motion_stage(p, t);
  if (stage == MotionStage::Waiting) return m;
  const double c = p.cruise;
  double s = 0.0;
  if (stage == MotionStage::RampIn) {
    const double x = tau / p.ease_in;
    m.speed = c * ramp_shape(p.ramp, x);
    s = c * p.ease_in * ramp_integral(p.ramp, x);
  } else if (stage == MotionStage::Cruise) {
    m.speed = c;
    s = 0.5 * c * p.ease_in + c * (tau - p.ease_in);
  } else if (stage == MotionStage::RampOut) {
    // The ramp down mirrored: 1 - x of it remains.
    const double remaining = 1.0 - (tau - p.ease_in - p.cruise_time) / p.ease_out;
    m.speed = c * ramp_shape(p.ramp, remaining);
    s = p.length - c * p.ease_out * ramp_integral(p.ramp, remaining);
  } else {
    s = p.length;
  }
  m.travelled = s;
  switch (p.end) {
    case EndMode::Stop: m.distance = std::clamp(s, 0.0, p.length); break;
    case EndMode::Loop: m.distance = std::fmod(s, p.length); break;
    case EndMode::PingPong: {
      const double folded = std::fmod(s, 2.0 * p.length);
      if (folded < p.length) {
        m.distance = folded;
      } else {
        m.distance = 2.0 * p.length - folded;
        m.direction = -1;
      }
      break;
    }
  }
  return m;
}

glm::dvec2 heading_rotation(const glm::dvec2& forward, const glm::dvec2& direction) {
  if (direction == glm::dvec2(0.0)) return {1.0, 0.0};
  // Ry(a) maps (x, z) to (x cos a + z sin a, -x sin a + z cos a): the angle of a vector is
  // atan2(x, z), and the heading is angle(direction) - angle(forward).
  const double c = direction.y * forward.y + direction.x * forward.x;
  const double s = direction.x * forward.y - direction.y * forward.x;
  const double len = std::hypot(c, s);
  return {c / len, s / len};
}

glm::dmat4 agent_world(const glm::dvec3& position, const glm::dvec2& cs, double scale) {
  glm::dmat4 m(0.0);
  m[0] = glm::dvec4(cs.x * scale, 0.0, -cs.y * scale, 0.0);
  m[1] = glm::dvec4(0.0, scale, 0.0, 0.0);
  m[2] = glm::dvec4(cs.y * scale, 0.0, cs.x * scale, 0.0);
  m[3] = glm::dvec4(position, 1.0);
  return m;
}

}  // namespace vkskin::scene
