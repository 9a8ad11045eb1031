// SPDX-License-Identifier: MIT
// `conform --ik random`: random SPEC 13 requests that a float32 solver can be held to SPEC 6 on
// (docs/ik.md, "conform --ik random"). Private to the app.
#pragma once

#include "vkskin/cpu/reference.hpp"
#include "vkskin/io/asset.hpp"
#include "vkskin/model/ik.hpp"

#include <glm/glm.hpp>

#include <random>
#include <vector>

namespace vkskin::app {

// The float32 rounding assumed of the GPU's pose: a joint's origin within kPosePositionUlps unit
// roundoffs (2^-24) of the largest origin on its path from the root, its 3x3 within
// kPoseRotationUlps (measured: 2-4 and 4-8 on W1, BrainStem and the Fox).
inline constexpr double kUnitRoundoff = 0x1p-24;
inline constexpr double kPosePositionUlps = 4.0;
inline constexpr double kPoseRotationUlps = 8.0;
// The float32 solve's own rounding of a correction, as a turn (rad, units of 2^-24): what applying
// any correction to a joint adds (measured: 0.5-1 on AnimatedMorphCube's joint of scale 100).
inline constexpr double kSolveRotationUlps = 4.0;
// A drawn request may add at most this fraction of a SPEC 6 tolerance through that rounding (the
// pose itself and the requests before it take some of the rest).
inline constexpr double kIkConditionLimit = 0.25;

// The request as the GPU gets it: every number rounded to float once.
IkRequest float_request(IkRequest r);

// The largest error a float32 solve of `request` on `world` (the double pose, skeleton order)
// should add, over its SPEC 6 tolerance: the request's corrections are solved again with each
// input joint's origin moved by its float rounding (above) along +-x, y, z and its 3x3 turned by
// its rounding about x, y, z; the root-sum-square of the corrections' change (rad) and of the
// solve's own rounding (kSolveRotationUlps) times the largest lever it turns (a subtree joint's distance or scale, a skinned vertex's distance) is
// compared with the joint, position and normal tolerances of SPEC 6. 0 for a request without
// a correction (weight 0).
double ik_condition(const io::Asset& asset, const std::vector<glm::dmat4>& world, const IkRequest& request);

// One pose's random requests (1-4, float values as the GPU gets them): two_bone on chains (a
// joint, its parent and grandparent with non-zero bones), targets between |l1 - l2| + 5% and 95%
// of the softened reach or 1.1-1.6 x the chain from the start, random poles, hinges, weights,
// soften and twist; aims at random points with random forward, up and offset. Reachability stays
// 5% from its boundaries so that float rounding cannot flip `reached`. A draw whose ik_condition
// exceeds kIkConditionLimit on the pose left by the requests before it is drawn again (up to 32
// times, then that request is left out). `pose` / `world`: the sampled pose, compose(pose).
std::vector<IkRequest> random_ik_requests(const io::Asset& asset, const cpu::LocalPose& pose,
                                          const std::vector<glm::dmat4>& world, std::mt19937& rng);

}  // namespace vkskin::app
