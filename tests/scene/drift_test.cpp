// SPDX-License-Identifier: MIT
// How far a float32 phase recurrence (what a GPU agent stage would run) drifts from the double
// reference over 10,000 frames (docs/scenes.md, "Scenes": the figure printed here).
#include "vkskin/scene/evaluate.hpp"
#include "test_util.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace vkskin;
using namespace vkskin::scene;
using namespace vkskin::scene_test;

namespace {

constexpr uint64_t kFrames = 10000;

double circular(double a, double b) {
  const double d = std::abs(a - b);
  return std::min(d, 1.0 - d);
}

// The recurrence in float throughout: dt, the midpoint speed, the blend space's speeds and
// durations, the rate and the sum, as a float32 kernel would compute them.
float float_rate(const BlendSpace& s, float v) {
  const auto& c = s.clips;
  if (v < float(c.front().speed)) return v / (float(c.front().speed) * float(c.front().duration));
  if (v >= float(c.back().speed)) return v / (float(c.back().speed) * float(c.back().duration));
  size_t k = 0;
  while (!(v < float(c[k + 1].speed))) ++k;
  const float a = (v - float(c[k].speed)) / (float(c[k + 1].speed) - float(c[k].speed));
  return v / ((1.0f - a) * float(c[k].speed) * float(c[k].duration) + a * float(c[k + 1].speed) * float(c[k + 1].duration));
}

struct Drift {
  double worst = 0.0;  // over every frame
  double last = 0.0;   // at frame kFrames
};

Drift measure(const Scene& s, size_t agent, bool float_rate_too) {
  const BlendSpace& space = s.characters[s.agents[agent].character].locomotion;
  const float dt = float(1.0 / s.fps);
  double pd = s.agents[agent].phase;
  float pf = float(pd);
  Drift d;
  for (uint64_t n = 0; n < kFrames; ++n) {
    const double tm = frame_time(s, n) + 0.5 / s.fps;
    const double v = sample_motion(s.agents[agent].motion, tm).speed;
    pd = step_agent_phase(s, agent, n, pd);
    const float rate = float_rate_too ? float_rate(space, float(v)) : float(phase_rate(space, v));
    const float sum = pf + dt * rate;
    pf = sum - std::floor(sum);
    if (pf >= 1.0f) pf = 0.0f;
    d.worst = std::max(d.worst, circular(pf, pd));
  }
  d.last = circular(pf, pd);
  return d;
}

TEST(SceneDrift, FloatPhaseRecurrenceOver10000Frames) {
  // The oracle scene (4 agents: stop and loop; below, between and above the clip speeds) and 200
  // agents of the plaza crowd.
  const Scene oracle_scene = load_scene(oracle("scenes/paths_fox.json"));
  const Scene plaza = load_scene(scenes_dir() / "plaza.json");
  Drift sum_only, all_float;
  std::vector<double> lasts;
  auto add = [&](const Scene& s, size_t i) {
    const Drift a = measure(s, i, false), b = measure(s, i, true);
    sum_only.worst = std::max(sum_only.worst, a.worst);
    all_float.worst = std::max(all_float.worst, b.worst);
    all_float.last = std::max(all_float.last, b.last);
    lasts.push_back(b.last);
  };
  for (size_t i = 0; i < oracle_scene.agents.size(); ++i) add(oracle_scene, i);
  for (size_t i = 0; i < 200; ++i) add(plaza, i);
  std::sort(lasts.begin(), lasts.end());
  const double median_last = lasts[lasts.size() / 2];
  std::printf("[ phase drift ] float32 vs double over %llu frames at 30 fps, %zu agents: float sum only: worst %.2e; "
              "all float: worst %.2e, at the last frame median %.2e, worst %.2e (cycles)\n",
              (unsigned long long)kFrames, lasts.size(), sum_only.worst, all_float.worst, median_last, all_float.last);
  // A float recurrence is usable for this many frames: well under a thousandth of a cycle
  // (the clips here last 0.7 - 1.2 s: about a millisecond). Not zero: the measurement is real.
  EXPECT_GT(all_float.worst, 0.0);
  EXPECT_LT(all_float.worst, 1e-3);
  EXPECT_LT(sum_only.worst, 1e-3);
}

// Replaying an agent is O(frames) and equals stepping the whole scene frame by frame.
TEST(SceneDrift, CursorAndReplayAgreeOverALongRun) {
  const Scene s = load_scene(oracle("scenes/paths_fox.json"));
  SceneCursor c = start_scene(s);
  for (uint64_t n = 0; n < 3000; ++n) step_scene(s, c);
  for (size_t i = 0; i < s.agents.size(); ++i) EXPECT_EQ(c.phase[i], agent_phase_at(s, i, 3000)) << i;
}

}  // namespace

namespace {

// Which representation of scene time a float32 kernel could use for SPEC 10's first hour: the
// distance along the path (loop: travelled modulo the length) from tau = t - start, at the
// frames 30,000 and 107,999 of fox_paths.json, against the double reference. (a) one float t;
// (b) t as two floats t_hi + t_lo (the agent stage's former push constants), tau = (t_hi - start)
// + t_lo, then float arithmetic; (c) an integer frame and a float offset: tau = float(n - n0) *
// dt + (n0 dt - start) with n0 the agent's start frame; (d) the host's double distance rounded to
// float once (what the agent stage takes now). Printed for docs/scenes.md; the test holds (d) to
// SPEC 6's 2.9e-5 m of this scene and shows (a)-(c) do not.
TEST(SceneDrift, TimeRepresentationsAtTheEndOfTheHour) {
  const Scene s = load_scene(scenes_dir() / "fox_paths.json");
  const float dt = float(1.0 / s.fps);
  double worst[4] = {0, 0, 0, 0};
  for (uint64_t n : {uint64_t(30000), uint64_t(107999)}) {
    const double t = frame_time(s, n);
    for (const Agent& a : s.agents) {
      const MotionProfile& m = a.motion;
      if (m.end == EndMode::Stop) continue;  // arrived long before: distance L either way
      const double exact = sample_motion(m, t).distance;
      auto distance_of = [&](float tau) {
        // The cruise formula and the loop / pingpong fold in float, as the former kernel did.
        const float c = float(m.cruise), len = float(m.length);
        const float sv = 0.5f * c * float(m.ease_in) + c * (tau - float(m.ease_in));
        if (m.end == EndMode::Loop) return double(sv - len * std::floor(sv / len));
        const float folded = sv - 2.0f * len * std::floor(sv / (2.0f * len));
        return double(folded < len ? folded : 2.0f * len - folded);
      };
      const float t_hi = float(t), t_lo = float(t - double(t_hi));
      const uint64_t n0 = uint64_t(std::ceil(m.start * s.fps));
      const float offset = float(double(n0) / s.fps - m.start);
      const double d[4] = {distance_of(float(t) - float(m.start)), distance_of((t_hi - float(m.start)) + t_lo),
                           distance_of(float(n - n0) * dt + offset), double(float(exact))};
      for (int k = 0; k < 4; ++k) worst[k] = std::max(worst[k], std::abs(d[k] - exact));
    }
  }
  std::printf("[ time as float at frames 30,000 and 107,999, loop / pingpong agents ] distance error: one float %.2e m, "
              "two floats %.2e m, frame + float offset %.2e m, host double rounded once %.2e m\n",
              worst[0], worst[1], worst[2], worst[3]);
  const double spec6 = 2.9e-5;  // SPEC 6's position bound for this scene's Fox at scale 0.02 (issue 20)
  EXPECT_LT(worst[3], spec6);
  EXPECT_GT(worst[1], spec6);
  EXPECT_GT(worst[2], spec6);
}

}  // namespace
