// SPDX-License-Identifier: MIT
// SPEC 10's limits on what a scene may say ("Limits"): anything outside is an error naming the
// field. Inside them both backends conform for the first hour of scene time, and one frame costs
// O(agents asked for) + O(log frames) + the agent's ramp frames (docs/limits.md, "Limits").
#pragma once

#include <cstddef>
#include <cstdint>

namespace vkskin::scene {

inline constexpr double kMinFps = 1.0, kMaxFps = 1000.0;
inline constexpr double kMaxCoordinate = 1e7;  ///< metres from the origin, every path point
inline constexpr double kMinPathLength = 1e-3, kMaxPathLength = 1e7;
inline constexpr size_t kMaxPathPoints = size_t(1) << 16;
inline constexpr double kMinCruise = 1e-3, kMaxCruise = 1e3;  ///< m/s
inline constexpr double kMaxDuration = 1e4;                   ///< seconds: ease_in, ease_out, start
inline constexpr double kMaxClipSpeed = 1e3;                  ///< |layer speed|, locomotion clip speeds
inline constexpr size_t kMaxCrowdCount = 1000000;
inline constexpr size_t kMaxCrowdPathPoints = 256;
inline constexpr uint64_t kMaxFrame = uint64_t(1) << 24;  ///< the last frame number a scene may be asked for
/// Memory for a scene beyond SPEC 8's bound for the file itself: 64 MiB + 4 KiB per agent + 64
/// bytes per path point.
inline constexpr uint64_t kSceneBaseBytes = uint64_t(64) << 20;
inline constexpr uint64_t kSceneBytesPerAgent = 4096, kSceneBytesPerPoint = 64;

}  // namespace vkskin::scene
