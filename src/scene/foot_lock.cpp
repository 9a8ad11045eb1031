// SPDX-License-Identifier: MIT
#include "vkskin/scene/foot_lock.hpp"

#include "vkskin/cpu/ik.hpp"
#include "vkskin/cpu/layers.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace vkskin::scene {
namespace {

glm::dvec3 origin(const glm::dmat4& m) { return glm::dvec3(m[3]); }

std::string leg_item(size_t k) { return "legs[" + std::to_string(k) + "]"; }

// `follow`: P moved toward the animated ankle A by the least fraction s in [0, 1] that brings it
// within `limit` of the hip H, the smaller root of |P - H + s (A - P)|^2 = limit^2 (written
// c / (-b + sqrt(b^2 - a c)), exact where a is small); A itself within the limit.
glm::dvec3 follow_target(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& hip, double limit) {
  const glm::dvec3 u = p - hip, v = a - p;
  const double qa = glm::dot(v, v), qb = glm::dot(u, v), qc = glm::dot(u, u) - limit * limit;
  const double root = std::sqrt(std::max(0.0, qb * qb - qa * qc));
  const double s = -qb + root > 0.0 ? std::min(1.0, qc / (-qb + root)) : 1.0;
  return p + s * v;
}

// The ankle's lowest model-space y in one clip, sampled as SPEC 10's `auto` analysis
// (t_i = i D / 1000).
double lowest_y(const io::Asset& asset, const Clip& clip, uint32_t ankle) {
  constexpr int kSamples = 1000;
  double lo = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= kSamples; ++i) {
    const double t = i == kSamples ? clip.duration : double(i) * clip.duration / kSamples;
    const std::vector<glm::dmat4> world =
        cpu::compose(asset.skeleton, cpu::sample_clip(asset.skeleton, &clip, t, WrapMode::Clamp));
    lo = std::min(lo, world[ankle][3].y);
  }
  return lo;
}

}  // namespace

FootLock make_foot_lock(const io::Asset& asset, const Character& ch, const std::vector<std::array<uint32_t, 3>>& given,
                        double release, double reach, std::span<const glm::dvec3> hinges) {
  const Skeleton& sk = asset.skeleton;
  std::vector<std::array<uint32_t, 3>> legs = given;
  if (legs.empty()) {
    if (ch.feet.empty()) throw Error("legs", "no legs given and the character has no `feet` to take them from");
    for (size_t f = 0; f < ch.feet.size(); ++f) {
      const uint32_t ankle = ch.feet[f];
      const int32_t knee = sk.parents[ankle];
      const int32_t hip = knee >= 0 ? sk.parents[size_t(knee)] : -1;
      if (hip < 0) {
        throw Error("legs", "foot '" + printable(sk.names[ankle]) + "' has no parent and grandparent to make a leg of");
      }
      legs.push_back({uint32_t(hip), uint32_t(knee), ankle});
    }
  }
  if (!std::isfinite(release) || release < 0.0 || release > kMaxDuration) {
    throw Error("release", "must be a finite number of seconds in [0, 1e4]");
  }
  if (!std::isfinite(reach) || !(reach > 0.0) || reach > 1.0) throw Error("reach", "must be in (0, 1]");
  FootLock lock;
  lock.release = release;
  lock.reach = reach;
  const std::vector<glm::dmat4> rest = cpu::compose(sk, cpu::rest_pose(sk));
  for (size_t k = 0; k < legs.size(); ++k) {
    const auto [hip, knee, ankle] = legs[k];
    for (size_t j = 0; j < 3; ++j) {
      if (legs[k][j] >= sk.joint_count()) throw Error(leg_item(k) + "[" + std::to_string(j) + "]", "joint index out of range");
    }
    if (!is_descendant(sk, knee, hip)) {
      throw Error(leg_item(k), "not a chain: knee '" + printable(sk.names[knee]) + "' is not a descendant of hip '" +
                                   printable(sk.names[hip]) + "'");
    }
    if (!is_descendant(sk, ankle, knee)) {
      throw Error(leg_item(k), "not a chain: ankle '" + printable(sk.names[ankle]) + "' is not a descendant of knee '" +
                                   printable(sk.names[knee]) + "'");
    }
    for (size_t e = 0; e < k; ++e) {
      if (lock.legs[e].ankle == ankle) throw Error(leg_item(k), "locks the same ankle as " + leg_item(e));
    }
    LockLeg leg;
    leg.hip = hip;
    leg.knee = knee;
    leg.ankle = ankle;
    try {
      leg.mid_axis = k < hinges.size() ? hinges[k] : cpu::default_mid_axis(rest[hip], rest[knee], rest[ankle]);
    } catch (const Error&) {
      throw Error(leg_item(k), "is straight in the rest pose, so the knee has no hinge to bend about");
    }
    for (size_t c = 0; c < weight_count(ch); ++c) leg.lowest.push_back(lowest_y(asset, asset.clips[weight_clip(ch, c)], ankle));
    lock.legs.push_back(leg);
  }
  return lock;
}

double plant_height(const Character& ch, const LockLeg& leg, std::span<const double> weights) {
  double y = 0.02 * ch.height;
  for (size_t c = 0; c < leg.lowest.size() && c < weights.size(); ++c) y += weights[c] * leg.lowest[c];
  return y;
}

std::vector<FootLockState> initial_foot_locks(const Scene& scene, size_t agent) {
  const Character& ch = scene.characters[scene.agents[agent].character];
  return std::vector<FootLockState>(ch.foot_lock ? ch.foot_lock->legs.size() : 0);
}

bool scene_has_ik(const Scene& scene) {
  for (const Character& ch : scene.characters) {
    if (ch.foot_lock) return true;
  }
  for (const Agent& a : scene.agents) {
    if (a.look_at) return true;
  }
  return false;
}

IkRequest look_at_aim(const LookAt& l) {
  IkRequest r;
  r.type = IkType::Aim;
  r.joint = l.joint;
  r.target = l.point;
  r.forward = l.forward;
  r.up = l.up;
  r.offset = l.offset;
  r.weight = l.weight;
  r.max_angle = std::min(3.141592653589793, l.limit_deg * (3.141592653589793 / 180.0));
  return r;
}

std::optional<IkRequest> look_at_request(const Scene& scene, const AgentFrame& frame) {
  const Agent& a = scene.agents[frame.agent];
  if (!a.look_at) return std::nullopt;
  const LookAt& l = *a.look_at;
  IkRequest r = look_at_aim(l);
  // Another agent's position at this frame (its world translation: no phase needed).
  if (l.agent) r.target = agent_frame(scene, *l.agent, frame.frame, 0.0).position;
  return r;
}

void step_foot_locks(const Scene& scene, const AgentFrame& frame, std::span<const glm::dmat4> world,
                     std::span<FootLockState> state, std::vector<IkRequest>& out) {
  const Character& ch = scene.characters[scene.agents[frame.agent].character];
  if (ch.foot_lock) {
    const FootLock& lock = *ch.foot_lock;
    if (state.size() != lock.legs.size()) throw Error("foot lock", "state of the wrong size");
    const glm::dmat4 to_model = glm::inverse(frame.world);
    // Per frame, 1 / (release fps): the weight reaches 0 `release` seconds after the release.
    const double fall = lock.release > 0.0 ? 1.0 / (lock.release * scene.fps) : 2.0;
    std::vector<double> weights(weight_count(ch));
    blend_weights(ch.locomotion, frame.blend, weights);
    for (size_t k = 0; k < lock.legs.size(); ++k) {
      const LockLeg& leg = lock.legs[k];
      FootLockState& s = state[k];
      const glm::dvec3 hip = origin(world[leg.hip]), knee = origin(world[leg.knee]), ankle = origin(world[leg.ankle]);
      const bool planted = (to_model * glm::dvec4(ankle, 1.0)).y <= plant_height(ch, leg, weights);
      const double limit = lock.reach * (glm::distance(hip, knee) + glm::distance(knee, ankle));
      if (s.locked) {
        const bool beyond = glm::distance(s.target, hip) > limit;
        if (planted && beyond && lock.follow) {
          // Where the animated ankle itself is beyond the reach, P is the animated ankle.
          s.target = glm::distance(ankle, hip) <= limit ? follow_target(s.target, ankle, hip, limit) : ankle;
        } else if (!planted || beyond) {
          s.locked = false;
          s.weight = std::max(0.0, s.weight - fall);
        }
      } else if (planted && !s.planted) {
        s.locked = true;
        s.target = ankle;
        s.weight = 1.0;
      } else {
        s.weight = std::max(0.0, s.weight - fall);
      }
      s.planted = planted;
      if (!(s.weight > 0.0)) continue;
      IkRequest r;
      r.type = IkType::TwoBone;
      r.start = leg.hip;
      r.mid = leg.knee;
      r.end = leg.ankle;
      r.target = s.target;
      // The hinge: the leg's bend in this pose (exact for any knee), the rest bend where it is straight.
      try {
        r.mid_axis = cpu::default_mid_axis(world[leg.hip], world[leg.knee], world[leg.ankle]);
        r.has_mid_axis = false;
      } catch (const Error&) {
        r.mid_axis = leg.mid_axis;
        r.has_mid_axis = true;
      }
      r.weight = s.weight;
      r.soften = 1.0;
      r.keep_end_rotation = true;
      // The knee's direction from the hip-ankle line; a straight leg: the one its hinge bends to.
      const glm::dvec3 line = ankle - hip;
      const double len = glm::length(line);
      glm::dvec3 pole = knee - hip;
      if (len > 0.0) pole -= line * (glm::dot(pole, line) / (len * len));
      if (!(glm::length(pole) > 1e-6 * glm::distance(hip, knee)) && len > 0.0) {
        pole = glm::cross(glm::dmat3(world[leg.knee]) * leg.mid_axis, line);
      }
      if (glm::length(pole) > 0.0) r.pole = pole;
      out.push_back(r);
    }
  }
  if (std::optional<IkRequest> look = look_at_request(scene, frame)) out.push_back(*look);
}

AgentPose evaluate_agent_pose_ik(const Scene& scene, const AgentFrame& frame, std::span<FootLockState> state, bool skin,
                                 std::vector<glm::dmat4>* unlocked_world) {
  const io::Asset& asset = scene.models[scene.characters[scene.agents[frame.agent].character].model];
  AgentPose pose = evaluate_agent_pose(scene, frame, false);
  if (unlocked_world != nullptr) *unlocked_world = pose.joint_world;
  std::vector<IkRequest> requests;
  step_foot_locks(scene, frame, pose.joint_world, state, requests);
  if (!requests.empty()) cpu::apply_ik(asset.skeleton, pose.local, pose.joint_world, requests, frame.world);
  finish_agent_pose(scene, frame, pose, skin);
  return pose;
}

namespace {

// The unlocked joint worlds of one agent frame by frame from `first` (the phase carried along).
class UnlockedFrames {
 public:
  UnlockedFrames(const Scene& scene, size_t agent)
      : scene_(scene), agent_(agent), ch_(scene.characters[scene.agents[agent].character]),
        asset_(scene.models[ch_.model]), schedule_(phase_schedule(scene, agent)) {}
  AgentFrame frame(uint64_t n, std::vector<glm::dmat4>& world) {
    const AgentFrame af = agent_frame(scene_, agent_, n, agent_phase_at(scene_, agent_, n, schedule_));
    agent_layer_stack(scene_, af, stack_);
    world = cpu::compose(asset_.skeleton, cpu::sample_layer_stack(asset_.skeleton, asset_.clips, ch_.masks, stack_), af.world);
    return af;
  }
  const Character& character() const { return ch_; }
  const PhaseSchedule& schedule() const { return schedule_; }

 private:
  const Scene& scene_;
  size_t agent_;
  const Character& ch_;
  const io::Asset& asset_;
  PhaseSchedule schedule_;
  LayerStack stack_;
};

bool leg_planted(const Scene& scene, const LockLeg& leg, const AgentFrame& af, std::span<const glm::dmat4> world) {
  const Character& ch = scene.characters[scene.agents[af.agent].character];
  std::vector<double> weights(weight_count(ch));
  blend_weights(ch.locomotion, af.blend, weights);
  return (glm::inverse(af.world) * glm::dvec4(origin(world[leg.ankle]), 1.0)).y <= plant_height(ch, leg, weights);
}

}  // namespace

std::vector<FootLockState> foot_locks_before(const Scene& scene, size_t agent, uint64_t frame) {
  std::vector<FootLockState> state = initial_foot_locks(scene, agent);
  if (state.empty() || frame == 0) return state;
  check_frame(scene, frame - 1);
  UnlockedFrames frames(scene, agent);
  const FootLock& lock = *frames.character().foot_lock;
  // Where the history starts to matter: per leg, going back from frame - 1, its last landing (a
  // lock starts there whatever came before) or, when it has been up for longer than the release,
  // that run of lifted frames (its weight is 0 there whatever came before). Then the frames from
  // the earliest of those are stepped forward: O(frames since the last landing + release).
  const uint64_t fade = lock.release > 0.0 ? uint64_t(std::ceil(lock.release * scene.fps)) + 1 : 1;
  const size_t legs = lock.legs.size();
  std::vector<bool> done(legs, false);
  std::vector<uint64_t> lifted(legs, 0);  // consecutive lifted frames seen, from frame - 1 back
  std::vector<bool> seen_planted(legs, false);
  uint64_t restart = frame - 1;
  size_t open = legs;
  std::vector<glm::dmat4> world;
  for (uint64_t n = frame; n-- > 0 && open > 0;) {
    const AgentFrame af = frames.frame(n, world);
    for (size_t k = 0; k < legs; ++k) {
      if (done[k]) continue;
      const bool planted = leg_planted(scene, lock.legs[k], af, world);
      if (planted) {
        seen_planted[k] = true;
      } else if (seen_planted[k]) {
        done[k] = true;  // n is lifted, n + 1 the landing
        --open;
      } else if (++lifted[k] >= fade) {
        done[k] = true;  // lifted since n for longer than the fade: weight 0
        --open;
      }
    }
    restart = n;
  }
  // Back at frame 0 with legs still open: frame 0's state is the initial one anyway.
  std::vector<IkRequest> ignored;
  for (uint64_t n = restart; n < frame; ++n) {
    const AgentFrame af = frames.frame(n, world);
    ignored.clear();
    step_foot_locks(scene, af, world, state, ignored);
  }
  return state;
}

}  // namespace vkskin::scene
