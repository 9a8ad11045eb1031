// SPDX-License-Identifier: MIT
// Motion along a path (SPEC 10): speed profiles with closed-form distance, end modes, heading and
// the agent's world transform. Plain data and free functions; nothing here keeps state.
//
// Profile of an agent that sets off at `start` (tau = t - start seconds on its way, r the ramp
// shape, R(x) = integral_0^x r, R(1) = 1/2 for every shape):
//   tau <= 0                  d = 0, v = 0
//   0 < tau < T_in            v = c r(tau / T_in),  d = c T_in R(tau / T_in)
//   cruise                    v = c,                d = D_in + c (tau - T_in),  D_in = c T_in / 2
//   stop: last T_out seconds  v = c r(1 - x),       d = L - c T_out R(1 - x),  x the ramp's fraction
//   stop: afterwards          d = L, v = 0
// with R(x) = x^2 / 2 (linear), x / 2 - sin(pi x) / (2 pi) (sine), x^3 - x^4 / 2 (smoothstep).
// `stop` lowers c to 2 L / (T_in + T_out) where the ramps at cruise would cover more than L (no
// cruise phase then). `loop` and `pingpong` ramp in and cruise for ever: the travelled distance s
// wraps modulo L (loop) or folds back and forth over [0, L] (pingpong, reversed while s mod 2L >= L).
#pragma once

#include "vkskin/scene/path.hpp"

#include <glm/glm.hpp>

#include <cstdint>

namespace vkskin::scene {

enum class Ramp : uint8_t { Linear = 0, Sine = 1, SmoothStep = 2 };
enum class EndMode : uint8_t { Stop = 0, Loop = 1, PingPong = 2 };
const char* ramp_name(Ramp ramp);        ///< "linear", "sine", "smoothstep"
const char* end_mode_name(EndMode end);  ///< "stop", "loop", "pingpong"

/// r(x) and R(x) = integral_0^x r(s) ds for x in [0, 1] (clamped).
double ramp_shape(Ramp ramp, double x);
double ramp_integral(Ramp ramp, double x);

/// What a scene file says about an agent's speed.
struct SpeedSpec {
  double cruise = 1.0;    ///< m/s, > 0
  double ease_in = 0.0;   ///< seconds, >= 0
  double ease_out = 0.0;  ///< seconds, >= 0 (unused by loop and pingpong)
  Ramp ramp = Ramp::Linear;
};

/// The profile resolved against the path length: the cruise really used and the phases' times.
struct MotionProfile {
  double length = 0.0;       ///< L
  double start = 0.0;        ///< scene time of setting off
  double cruise = 0.0;       ///< c (lowered for a short stop path)
  bool cruise_lowered = false;
  double ease_in = 0.0;      ///< T_in
  double ease_out = 0.0;     ///< T_out (0 for loop and pingpong)
  double cruise_time = 0.0;  ///< stop: seconds at cruise (0 when lowered); loop / pingpong: unused
  double end_time = 0.0;     ///< stop: scene time of arrival; loop / pingpong: +infinity
  Ramp ramp = Ramp::Linear;
  EndMode end = EndMode::Stop;
};

/// Throws vkskin::Error ("speed.cruise", ...) outside SPEC 10's limits (scene/limits.hpp): cruise
/// in [1e-3, 1e3] m/s, ease durations and start in [0, 1e4] s, path length in [1e-3, 1e7] m.
MotionProfile make_motion_profile(const SpeedSpec& speed, EndMode end, double start, double path_length);

struct MotionSample {
  double travelled = 0.0;  ///< s: distance travelled since the start (not wrapped)
  double distance = 0.0;   ///< d: position on the path in [0, L]
  double speed = 0.0;      ///< v >= 0
  int direction = 1;       ///< +1 along the path, -1 on a pingpong return
};

/// Which part of the profile scene time t falls in; the speed is constant (0 or cruise) in
/// Waiting, Cruise and Arrived. Non-decreasing in t; sample_motion takes the same branches.
enum class MotionStage : uint8_t { Waiting = 0, RampIn = 1, Cruise = 2, RampOut = 3, Arrived = 4 };
MotionStage motion_stage(const MotionProfile& profile, double t);

/// Closed form at scene time t. No allocation.
MotionSample sample_motion(const MotionProfile& profile, double t);

/// The character's heading: a rotation about +Y taking the forward axis's horizontal part to
/// `direction` (both unit (x, z) vectors), as (cos, sin) of the angle; (1, 0) where direction is 0.
glm::dvec2 heading_rotation(const glm::dvec2& forward, const glm::dvec2& direction);

/// Agent world = T(position) * Ry(heading) * S(scale) (SPEC 10), column-major.
glm::dmat4 agent_world(const glm::dvec3& position, const glm::dvec2& heading_cos_sin, double scale);

}  // namespace vkskin::scene
