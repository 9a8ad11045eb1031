// How far a float32 phase recurrence (what a GPU agent stage would run) drifts from the double
// reference over 10,000 frames (README, "Scenes": the figure printed here).
#include "scene/evaluate.hpp"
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
