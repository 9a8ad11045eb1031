// SPDX-License-Identifier: MIT
// Foot locking and look-at in scenes (SPEC 13; docs/ik.md, "Scenes"), the CPU reference in double.
//
// Per frame and leg, on the pose before IK (step_foot_locks):
//  - planted: the ankle's model-space y <= plant_height(): its lowest y in each clip of the blend
//    space (locomotion clips and idle, sampled as SPEC 10's `auto` analysis), weighted by the
//    frame's blend weights, + 2% of the character's height;
//  - a lock starts at a planted frame that follows an unplanted one (or frame 0): P = the ankle's
//    world position, weight 1;
//  - a lock is released at the first frame the foot is not planted or |P - hip| > reach (l1 + l2)
//    (bone lengths of the frame's pose); from that frame on the weight falls by 1 / (release fps)
//    per frame to 0 (release 0: at once), the target staying P; a new lock needs a new landing;
//  - while the weight is > 0, a two_bone request (hip, knee, ankle) drives the ankle to P, its
//    pole the knee's direction from the hip-ankle line of the unlocked pose, its hinge the knee's
//    rest-pose bend (LockLeg::mid_axis), soften 1, the ankle's world rotation kept as animated.
// Then the look-at (one aim request, max angle limit_deg). The state is every leg's
// FootLockState, stepped once per frame from frame 0 like the phase.
#pragma once

#include "vkskin/cpu/reference.hpp"
#include "vkskin/model/ik.hpp"
#include "vkskin/scene/evaluate.hpp"
#include "vkskin/scene/scene.hpp"

#include <glm/glm.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace vkskin::scene {

/// Legs given by joint index ([hip, knee, ankle]); empty: each foot with its parent and grandparent.
/// Checks the chains (Error item "legs[k]" / "legs[k][j]"), takes each knee's rest-pose hinge and
/// measures plant_y from the character's locomotion clips.
/// `hinges` (optional, one per leg, unit, in the knee's space) replaces the rest-pose bend (a
/// skeleton built straight, as W1's).
FootLock make_foot_lock(const io::Asset& asset, const Character& character, const std::vector<std::array<uint32_t, 3>>& legs,
                        double release, double reach, std::span<const glm::dvec3> hinges = {});

/// The model-space y at or below which the leg's ankle counts as planted, at blend weights
/// `weights` (scene::agent_weights order).
double plant_height(const Character& character, const LockLeg& leg, std::span<const double> weights);

struct FootLockState {
  bool planted = false;  ///< at the last frame stepped
  bool locked = false;
  double weight = 0.0;  ///< of the lock's request (1 while locked, falling after a release)
  glm::dvec3 target{0.0};  ///< P, world
};

/// The agent's states before frame 0 (one per leg of its character; empty without foot_lock).
std::vector<FootLockState> initial_foot_locks(const Scene& scene, size_t agent);

/// Steps every leg's state by frame `frame.frame` from the unlocked joint worlds (agent world
/// applied) and appends the frame's requests (legs of weight > 0, then the look-at) to `out`.
void step_foot_locks(const Scene& scene, const AgentFrame& frame, std::span<const glm::dmat4> world,
                     std::span<FootLockState> state, std::vector<IkRequest>& out);
/// A look-at's aim request (target its point), as its checks and the frames use it.
IkRequest look_at_aim(const LookAt& look_at);
/// The look-at request of the frame (none when the agent has none).
std::optional<IkRequest> look_at_request(const Scene& scene, const AgentFrame& frame);

/// True when the scene has foot locking or a look-at anywhere (IK runs at all).
bool scene_has_ik(const Scene& scene);

/// An agent's pose with IK: sample, compose, step the locks (`state`, after frame - 1 on entry,
/// after `frame` on return), apply the requests (cpu::apply_ik), then node worlds and skinning.
/// `unlocked_world` (optional) receives the joint worlds before IK.
AgentPose evaluate_agent_pose_ik(const Scene& scene, const AgentFrame& frame, std::span<FootLockState> state, bool skin,
                                 std::vector<glm::dmat4>* unlocked_world = nullptr);

/// The states after frame `frame` - 1 (before frame 0: initial), replaying frames 0 .. frame - 1
/// of the agent (O(frame): the lock's history has no closed form).
std::vector<FootLockState> foot_locks_before(const Scene& scene, size_t agent, uint64_t frame);

}  // namespace vkskin::scene
