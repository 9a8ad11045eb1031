// SPDX-License-Identifier: MIT
#include "vkskin/scene/locomotion.hpp"

#include "vkskin/cpu/reference.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vkskin::scene {

namespace {

// The interval of the blend space: k with s_k <= v < s_k+1 and a in [0, 1); k = n - 1 (a = 0) at or
// above the fastest; k = -1 below the slowest.
struct Interval {
  long k = -1;
  double a = 0.0;
};

Interval find_interval(const BlendSpace& space, double v) {
  const auto& c = space.clips;
  if (v < c.front().speed) return {-1, 0.0};
  if (v >= c.back().speed) return {long(c.size()) - 1, 0.0};
  // First clip faster than v; v lies in [s_k, s_k+1).
  const auto it = std::upper_bound(c.begin(), c.end(), v,
                                   [](double speed, const LocomotionClip& clip) { return speed < clip.speed; });
  const long k = long(it - c.begin()) - 1;
  const double a = (v - c[size_t(k)].speed) / (c[size_t(k) + 1].speed - c[size_t(k)].speed);
  return {k, a};
}

}  // namespace

LocomotionBlend locomotion_blend(const BlendSpace& space, double v) {
  LocomotionBlend b;
  const Interval iv = find_interval(space, v);
  if (iv.k < 0) {
    b.first = b.second = 0;
    if (space.idle) {
      const double share = std::clamp(v / space.clips.front().speed, 0.0, 1.0);
      b.second_is_idle = true;
      b.weight_first = share;
      b.weight_second = 1.0 - share;
    }
    return b;
  }
  const uint32_t k = uint32_t(iv.k);
  b.first = k;
  b.second = k + 1 < space.clips.size() ? k + 1 : k;
  b.weight_first = 1.0 - iv.a;
  b.weight_second = iv.a;
  return b;
}

double phase_rate(const BlendSpace& space, double v) {
  const auto& c = space.clips;
  const Interval iv = find_interval(space, v);
  if (iv.k < 0) return v / (c.front().speed * c.front().duration);
  const LocomotionClip& lo = c[size_t(iv.k)];
  if (size_t(iv.k) + 1 >= c.size()) return v / (lo.speed * lo.duration);
  const LocomotionClip& hi = c[size_t(iv.k) + 1];
  return v / ((1.0 - iv.a) * lo.speed * lo.duration + iv.a * hi.speed * hi.duration);
}

double step_phase(const BlendSpace& space, double phase, double dt, double midpoint_speed) {
  const double p = phase + dt * phase_rate(space, midpoint_speed);
  const double f = p - std::floor(p);
  // p just below an integer can round to 1.0; the phase stays in [0, 1).
  return f < 1.0 ? f : 0.0;
}

void blend_weights(const BlendSpace& space, const LocomotionBlend& blend, std::span<double> out) {
  std::fill(out.begin(), out.end(), 0.0);
  out[blend.first] += blend.weight_first;
  out[blend.second_is_idle ? space.clips.size() : blend.second] += blend.weight_second;
}

double character_height(const Skeleton& skeleton) {
  const std::vector<glm::dmat4> world = cpu::compose(skeleton, cpu::rest_pose(skeleton));
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const glm::dmat4& m : world) {
    lo = std::min(lo, m[3].y);
    hi = std::max(hi, m[3].y);
  }
  return world.empty() ? 0.0 : hi - lo;
}

double auto_root_speed(const Skeleton& skeleton, const Clip& clip, std::span<const uint32_t> feet,
                       const glm::dvec3& forward, double height, double scale) {
  const std::string item = "clip '" + printable(clip.name) + "'";
  constexpr int kSamples = 1000;
  const double duration = clip.duration;
  if (!(duration > 0.0)) throw Error(item, "has zero duration, so `auto` cannot measure its speed");
  const glm::dvec2 back = -glm::normalize(glm::dvec2(forward.x, forward.z));
  // feet_at[i * F + f]: foot f's model-space position at t_i.
  const size_t nf = feet.size();
  std::vector<glm::dvec3> at(size_t(kSamples + 1) * nf);
  for (int i = 0; i <= kSamples; ++i) {
    const double t = i == kSamples ? duration : double(i) * duration / kSamples;
    const std::vector<glm::dmat4> world =
        cpu::compose(skeleton, cpu::sample_clip(skeleton, &clip, t, WrapMode::Clamp));
    for (size_t f = 0; f < nf; ++f) at[size_t(i) * nf + f] = glm::dvec3(world[feet[f]][3]);
  }
  std::vector<double> lowest(nf, std::numeric_limits<double>::infinity());
  for (int i = 0; i <= kSamples; ++i) {
    for (size_t f = 0; f < nf; ++f) lowest[f] = std::min(lowest[f], at[size_t(i) * nf + f].y);
  }
  const double tolerance = 0.02 * height;
  double sum = 0.0;
  int counted = 0;
  for (int i = 0; i < kSamples; ++i) {
    size_t low = 0;
    for (size_t f = 1; f < nf; ++f) {
      if (at[size_t(i) * nf + f].y < at[size_t(i) * nf + low].y) low = f;
    }
    const glm::dvec3& here = at[size_t(i) * nf + low];
    if (here.y - lowest[low] > tolerance) continue;
    const glm::dvec3 step = at[size_t(i + 1) * nf + low] - here;
    sum += glm::dot(glm::dvec2(step.x, step.z), back);
    ++counted;
  }
  if (counted == 0) throw Error(item, "no planted foot step, so `auto` cannot measure its speed");
  const double speed = sum / (counted * duration / kSamples) * scale;
  if (!std::isfinite(speed) || !(speed > 0.0)) {
    throw Error(item, "`auto` speed is not positive (" + std::to_string(speed) +
                          " m/s): do the planted feet move backwards along -forward?");
  }
  return speed;
}

void collect_foot_slide(std::span<const glm::dvec3> foot_world, std::span<const double> agent_speed, double fps,
                        double plant_tolerance, FootSlideSamples& out) {
  const size_t n = std::min(foot_world.size(), agent_speed.size());
  if (n < 2) return;
  double lowest = std::numeric_limits<double>::infinity();
  for (size_t f = 0; f < n; ++f) lowest = std::min(lowest, foot_world[f].y);
  for (size_t f = 0; f + 1 < n; ++f) {
    if (foot_world[f].y - lowest > plant_tolerance) continue;
    const glm::dvec3 d = foot_world[f + 1] - foot_world[f];
    const double slide = std::hypot(d.x, d.z) * fps;
    out.speeds.push_back(slide);
    if (agent_speed[f] > 0.0) out.fractions.push_back(slide / agent_speed[f]);
  }
}

namespace {

double quantile_sorted(const std::vector<double>& v, double q) {
  if (v.empty()) return 0.0;
  const double pos = q * double(v.size() - 1);
  const size_t i = size_t(std::floor(pos));
  const size_t j = std::min(i + 1, v.size() - 1);
  return v[i] + (v[j] - v[i]) * (pos - double(i));
}

}  // namespace

FootSlide summarize_foot_slide(FootSlideSamples& samples) {
  std::sort(samples.speeds.begin(), samples.speeds.end());
  std::sort(samples.fractions.begin(), samples.fractions.end());
  FootSlide r;
  r.samples = samples.speeds.size();
  r.fraction_samples = samples.fractions.size();
  r.median_mps = quantile_sorted(samples.speeds, 0.5);
  r.p95_mps = quantile_sorted(samples.speeds, 0.95);
  r.median_fraction = quantile_sorted(samples.fractions, 0.5);
  r.p95_fraction = quantile_sorted(samples.fractions, 0.95);
  return r;
}

}  // namespace vkskin::scene
