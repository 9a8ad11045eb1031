// SPDX-License-Identifier: MIT
// Locomotion (SPEC 10): the 1D blend space over clips sorted by speed, the shared phase and its
// per-frame recurrence, `auto` root speeds from the feet, and the foot slide metric.
#pragma once

#include "vkskin/model/clip.hpp"
#include "vkskin/model/skeleton.hpp"

#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vkskin::scene {

struct LocomotionClip {
  uint32_t clip = 0;      ///< index into the model's clips
  double speed = 0.0;     ///< m/s in scene units (the `auto` result already scaled)
  double duration = 0.0;  ///< the clip's duration, seconds (> 0)
  bool auto_speed = false;
};

struct IdleClip {
  uint32_t clip = 0;
  double duration = 0.0;
};

/// Clips sorted by strictly increasing speed (at least one); optional idle.
struct BlendSpace {
  std::vector<LocomotionClip> clips;
  std::optional<IdleClip> idle;
};

/// The blend at one speed: at most two clips have non-zero weight. `first` / `second` index
/// BlendSpace::clips; `second_is_idle` makes `second` the idle clip instead. weight_first +
/// weight_second = 1 (one of them may be 0; then both may name the same clip).
struct LocomotionBlend {
  uint32_t first = 0;
  uint32_t second = 0;
  bool second_is_idle = false;
  double weight_first = 1.0;
  double weight_second = 0.0;
};

/// SPEC 10: between s_k <= v < s_k+1 the pair (k, k+1) with a = (v - s_k) / (s_k+1 - s_k); at or
/// above the fastest it alone; below the slowest s_0 that clip alone, or with an idle clip the
/// slowest at v / s_0 and idle at 1 - v / s_0.
LocomotionBlend locomotion_blend(const BlendSpace& space, double speed);

/// dp/dt = v / ((1 - a) s_k dur_k + a s_k+1 dur_k+1); v / (s_0 dur_0) below the slowest,
/// v / (s_n dur_n) above the fastest.
double phase_rate(const BlendSpace& space, double speed);

/// One frame of the phase recurrence: frac(phase + dt * rate(v at the frame's midpoint)), in [0, 1).
double step_phase(const BlendSpace& space, double phase, double dt, double midpoint_speed);

/// Weights of every locomotion clip (in BlendSpace order) then the idle clip when there is one,
/// zeros included: out.size() must be clips.size() + (idle ? 1 : 0).
void blend_weights(const BlendSpace& space, const LocomotionBlend& blend, std::span<double> out);

/// The character's height for the `auto` and foot slide rules: the y extent of the rest-pose
/// joint origins (every joint of the skeleton, model space).
double character_height(const Skeleton& skeleton);

/// SPEC 10 `auto` root speed of an in-place clip, in scene units (times scale): sampled at
/// t_i = i D / 1000, i = 0..1000, in model space; step i -> i + 1 counts when the lowest foot at
/// t_i (first listed on a tie) is within 2% of `height` of that foot's lowest sampled y, and adds
/// its horizontal displacement projected on -forward. Throws vkskin::Error(clip name, ...) when no
/// step counts or the result is not a finite speed > 0.
double auto_root_speed(const Skeleton& skeleton, const Clip& clip, std::span<const uint32_t> feet,
                       const glm::dvec3& forward, double height, double scale);

/// Foot slide (SPEC 10), as samples the caller collects agent by agent, then summarizes.
struct FootSlideSamples {
  std::vector<double> speeds;     ///< m/s, every planted sample
  std::vector<double> fractions;  ///< speed / agent speed, samples at agent speed 0 left out
};

/// One agent's foot over a run: foot_world[f] its world position at frame f, agent_speed[f] the
/// agent's speed then. A frame f < N - 1 is a sample when the foot's y is within `plant_tolerance`
/// (2% of height x scale) of its lowest y over the run; its value is the horizontal distance to
/// frame f + 1 times fps. Appends to `out` (allocation only there).
void collect_foot_slide(std::span<const glm::dvec3> foot_world, std::span<const double> agent_speed, double fps,
                        double plant_tolerance, FootSlideSamples& out);

struct FootSlide {
  double median_mps = 0.0;
  double p95_mps = 0.0;
  double median_fraction = 0.0;
  double p95_fraction = 0.0;
  size_t samples = 0;
  size_t fraction_samples = 0;
};

/// Median and 95th percentile, each the linear interpolation between the order statistics at
/// q (n - 1) (0 when there are no samples). Sorts the samples in place.
FootSlide summarize_foot_slide(FootSlideSamples& samples);

}  // namespace vkskin::scene
