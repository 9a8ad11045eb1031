// SPDX-License-Identifier: MIT
// Foot locking and look-at in scenes (SPEC 13; docs/ik.md "Scenes"), the CPU reference: the lock
// rule frame by frame on the shipped fox_paths scene (the ankle held at P, the weight's linear
// fall, the ankle's world rotation and the leg's bone lengths kept), the state reached at any
// frame without stepping (foot_locks_before) equal to the stepped one, the look-at following
// another agent within its limit, and the parse errors.
#include "vkskin/scene/foot_lock.hpp"
#include "test_util.hpp"

#include "vkskin/cpu/layers.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <string>

using namespace vkskin;

namespace {

// The shipped fox_paths (SPEC 13's release), or with `follow` and reach 0.98.
scene::Scene fox_paths(bool follow = false) {
  std::ifstream in(scene_test::scenes_dir() / "fox_paths.json");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string key = "\"reach\": 1.0 }";
  EXPECT_NE(text.find(key), std::string::npos);
  if (follow && text.find(key) != std::string::npos) text.replace(text.find(key), key.size(), "\"reach\": 0.98, \"follow\": true }");
  return scene::parse_scene(text, "fox_paths.json", scene_test::scenes_dir());
}

double rotation_error(const glm::dmat4& a, const glm::dmat4& b) {
  double e = 0.0;
  for (int c = 0; c < 3; ++c) {
    const glm::dvec3 x = glm::normalize(glm::dvec3(a[c])), y = glm::normalize(glm::dvec3(b[c]));
    e = std::max(e, glm::length(x - y));
  }
  return e;
}

// Frames 0..frames-1 of one agent, stepped as vkskin scene does, with checks per frame.
struct Stepped {
  std::vector<std::vector<scene::FootLockState>> after;  // [frame]: the state after it
  double worst_bone = 0.0, worst_held = 0.0, worst_rotation = 0.0;
  size_t locked_frames = 0, fading_frames = 0;
};

Stepped step_agent(const scene::Scene& s, size_t agent, uint64_t frames) {
  const scene::Character& ch = s.characters[s.agents[agent].character];
  const io::Asset& asset = s.models[ch.model];
  std::vector<scene::FootLockState> state = scene::initial_foot_locks(s, agent);
  Stepped out;
  double phase = s.agents[agent].phase, cruise = 0.0;
  const scene::PhaseSchedule schedule = scene::phase_schedule(s, agent);
  for (uint64_t f = 0; f < frames; ++f) {
    const scene::AgentFrame af = scene::agent_frame(s, agent, f, phase);
    const std::vector<scene::FootLockState> before = state;
    std::vector<glm::dmat4> unlocked;
    const scene::AgentPose pose = scene::evaluate_agent_pose_ik(s, af, state, false, &unlocked);
    for (size_t k = 0; k < ch.foot_lock->legs.size(); ++k) {
      const scene::LockLeg& leg = ch.foot_lock->legs[k];
      const scene::FootLockState& st = state[k];
      // Bone lengths of every joint of the leg (hip .. ankle and the joints between).
      for (uint32_t j = leg.ankle; j != leg.hip; j = uint32_t(asset.skeleton.parents[j])) {
        const uint32_t p = uint32_t(asset.skeleton.parents[j]);
        const double l0 = glm::distance(glm::dvec3(unlocked[j][3]), glm::dvec3(unlocked[p][3]));
        const double l1 = glm::distance(glm::dvec3(pose.joint_world[j][3]), glm::dvec3(pose.joint_world[p][3]));
        out.worst_bone = std::max(out.worst_bone, std::abs(l1 - l0) / l0);
      }
      out.worst_rotation = std::max(out.worst_rotation, rotation_error(pose.joint_world[leg.ankle], unlocked[leg.ankle]));
      if (st.locked) {
        ++out.locked_frames;
        EXPECT_EQ(st.weight, 1.0);
        out.worst_held = std::max(out.worst_held, glm::distance(glm::dvec3(pose.joint_world[leg.ankle][3]), st.target));
        if (before[k].locked) {
          // P stays (with `follow` it may move: FollowKeepsTheLockWithinReach).
          if (!ch.foot_lock->follow) EXPECT_EQ(st.target, before[k].target) << "frame " << f << " leg " << k;
        } else {
          // A landing: P is the unlocked ankle of this frame.
          EXPECT_EQ(st.target, glm::dvec3(unlocked[leg.ankle][3])) << "frame " << f;
          EXPECT_FALSE(before[k].planted) << "frame " << f;
        }
      } else if (before[k].weight > 0.0) {
        ++out.fading_frames;
        // Linear fall over `release` seconds (0.15 s at 30 fps: 1 / 4.5 per frame), P kept.
        EXPECT_NEAR(st.weight, std::max(0.0, before[k].weight - 1.0 / 4.5), 1e-12) << "frame " << f;
        EXPECT_EQ(st.target, before[k].target);
      }
    }
    out.after.push_back(state);
    phase = scene::next_phase(s, agent, schedule, f, phase, cruise);
  }
  return out;
}

}  // namespace

TEST(FootLock, LockRuleOnFoxPaths) {
  const scene::Scene s = fox_paths();
  ASSERT_TRUE(s.characters[0].foot_lock.has_value());
  ASSERT_EQ(s.characters[0].foot_lock->legs.size(), 2u);
  EXPECT_EQ(s.characters[0].foot_lock->reach, 1.0);
  for (size_t agent : {0u, 1u}) {
    const Stepped r = step_agent(s, agent, 90);
    EXPECT_GT(r.locked_frames, 20u) << agent;
    EXPECT_GT(r.fading_frames, 4u) << agent;
    // While locked within reach the ankle is at P (reach 1: the leg at most straight).
    EXPECT_LE(r.worst_held, 1e-9) << agent;
    EXPECT_LE(r.worst_bone, 1e-5) << agent;  // SPEC 13: leg bone lengths within 1e-5 relative
    EXPECT_LE(r.worst_rotation, 1e-9) << agent;  // the ankle's world rotation as animated
    std::printf("[ agent %zu, 90 frames ] %zu locked, %zu fading leg frames; |ankle - P| %.1e m, bone lengths %.1e "
                "relative, ankle rotation %.1e\n",
                agent, r.locked_frames, r.fading_frames, r.worst_held, r.worst_bone, r.worst_rotation);
  }
}

// The state at a frame without stepping there (a jump: eval --frame N, a GPU seed) is the
// stepped one, on a moving and a standing agent, during locks and fades.
TEST(FootLock, StateAtAnyFrameEqualsTheSteppedOne) {
  const scene::Scene s = fox_paths();
  for (size_t agent : {0u, 3u}) {
    const Stepped r = step_agent(s, agent, 80);
    for (uint64_t f : {1u, 17u, 44u, 45u, 46u, 47u, 48u, 49u, 50u, 51u, 52u, 60u, 79u, 80u}) {
      const std::vector<scene::FootLockState> direct = scene::foot_locks_before(s, agent, f);
      const std::vector<scene::FootLockState>& stepped = r.after[f - 1];
      ASSERT_EQ(direct.size(), stepped.size());
      for (size_t k = 0; k < direct.size(); ++k) {
        EXPECT_EQ(direct[k].locked, stepped[k].locked) << agent << " " << f << " " << k;
        EXPECT_EQ(direct[k].planted, stepped[k].planted) << agent << " " << f << " " << k;
        EXPECT_NEAR(direct[k].weight, stepped[k].weight, 1e-12) << agent << " " << f << " " << k;
        if (direct[k].weight > 0.0) EXPECT_EQ(direct[k].target, stepped[k].target) << agent << " " << f << " " << k;
      }
    }
  }
}

// Agent 2 of fox_paths looks at agent 0 (limit 70 degrees): its head's forward axis turns to
// agent 0's position of each frame, or by exactly the limit when that is farther.
namespace {

// An agent's head at frame f against its look-at target (world): the angle from the head's
// forward to the target, the turn of the forward axis, and the angle of the head's world rotation
// change (P R c (P R)^-1), all in radians.
struct HeadAim {
  double to_target = 0.0, forward_turn = 0.0, angle = 0.0;
};

HeadAim head_aim(const scene::Scene& s, size_t agent, uint64_t f, const glm::dvec3& target) {
  const scene::Agent& a = s.agents[agent];
  const uint32_t head = a.look_at->joint;
  const scene::AgentFrame af = scene::agent_frame(s, agent, f, scene::agent_phase_at(s, agent, f));
  std::vector<scene::FootLockState> locks = scene::foot_locks_before(s, agent, f);
  std::vector<glm::dmat4> unlocked;
  const scene::AgentPose pose = scene::evaluate_agent_pose_ik(s, af, locks, false, &unlocked);
  const glm::dvec3 eye(pose.joint_world[head][3]);
  const glm::dvec3 forward = glm::normalize(glm::dmat3(pose.joint_world[head]) * a.look_at->forward);
  const glm::dvec3 before = glm::normalize(glm::dmat3(unlocked[head]) * a.look_at->forward);
  HeadAim h;
  h.to_target = std::acos(std::clamp(glm::dot(forward, glm::normalize(target - eye)), -1.0, 1.0));
  h.forward_turn = std::acos(std::clamp(glm::dot(forward, before), -1.0, 1.0));
  glm::dmat3 ra(pose.joint_world[head]), rb(unlocked[head]);
  for (int c = 0; c < 3; ++c) {
    ra[c] = glm::normalize(ra[c]);
    rb[c] = glm::normalize(rb[c]);
  }
  const glm::dmat3 turn = ra * glm::transpose(rb);
  h.angle = std::acos(std::clamp((turn[0][0] + turn[1][1] + turn[2][2] - 1.0) / 2.0, -1.0, 1.0));
  return h;
}

// Counts frames where the head aims at the target (a correction below the limit) and where it
// is turned by the limit, expecting one or the other.
void expect_aimed_or_limited(const HeadAim& h, double limit, size_t& aimed, size_t& limited, const std::string& what) {
  EXPECT_LE(h.forward_turn, limit + 1e-6) << what;
  if (h.angle < limit - 1e-6) {
    EXPECT_LE(h.to_target, 1e-6) << what << ": a correction below the limit aims at the target";
    ++aimed;
  } else {
    EXPECT_NEAR(h.angle, limit, 1e-6) << what;
    ++limited;
  }
}

}  // namespace

TEST(FootLock, LookAtFollowsAnotherAgentWithinItsLimit) {
  const scene::Scene s = fox_paths();
  const scene::Agent& a = s.agents[2];
  ASSERT_TRUE(a.look_at && a.look_at->agent);
  EXPECT_EQ(*a.look_at->agent, 0u);
  size_t aimed = 0, limited = 0;
  for (uint64_t f : {0u, 40u, 120u, 200u, 260u}) {
    const glm::dvec3 target = scene::agent_frame(s, 0, f, 0.0).position;
    expect_aimed_or_limited(head_aim(s, 2, f, target), 70.0 * 3.141592653589793 / 180.0, aimed, limited,
                            "frame " + std::to_string(f));
  }
  EXPECT_GT(aimed, 0u);
  EXPECT_GT(limited, 0u);
  std::printf("[ look-at ] %zu frames aimed at agent 0, %zu turned by the 70 degree limit\n", aimed, limited);
}

namespace {

std::string scene_text(const std::string& foot_lock, const std::string& look_at) {
  return R"({"format": "vkskin-scene/1", "fps": 30,
    "characters": {"fox": {"model": "Fox.glb", "scale": 0.02, "forward": [0, 0, 1],
      "locomotion": [{"clip": "Walk", "speed": "auto"}], "feet": ["b_LeftFoot02_018", "b_RightFoot02_022"])" +
         (foot_lock.empty() ? "" : ", \"foot_lock\": " + foot_lock) + R"(}},
    "agents": [{"character": "fox", "path": {"type": "polyline", "points": [[0, 0, 0], [4, 0, 0]]},
                "speed": {"cruise": 1.0})" +
         (look_at.empty() ? "" : ", \"look_at\": " + look_at) + "}]}";
}

// The error a scene text gives ("no error" when it parses).
std::string error_of(const std::string& text) {
  try {
    scene::parse_scene(text, "t.json", scene_test::models_dir());
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

std::string parse_error(const std::string& foot_lock, const std::string& look_at) {
  return error_of(scene_text(foot_lock, look_at));
}

}  // namespace

TEST(FootLock, ParseErrorsNameTheField) {
  EXPECT_EQ(parse_error("", ""), "no error");
  EXPECT_EQ(parse_error("true", ""), "no error");
  EXPECT_EQ(parse_error("false", ""), "no error");
  EXPECT_FALSE(scene::parse_scene(scene_text("false", ""), "t.json", scene_test::models_dir()).characters[0].foot_lock);
  const struct {
    std::string lock, look, expected;
  } cases[] = {
      {R"({"legs": [["b_LeftLeg02_016", "b_LeftLeg01_015", "b_LeftFoot02_018"]]})", "",
       "t.json: characters.fox.foot_lock.legs[0]: not a chain: knee 'b_LeftLeg01_015' is not a descendant of hip 'b_LeftLeg02_016'"},
      {R"({"legs": [["b_LeftLeg01_015", "b_LeftLeg02_016", "b_RightFoot02_022"]]})", "",
       "t.json: characters.fox.foot_lock.legs[0]: not a chain: ankle 'b_RightFoot02_022' is not a descendant of knee 'b_LeftLeg02_016'"},
      {R"({"legs": [["b_LeftLeg01_015", "knee", "b_LeftFoot02_018"]]})", "",
       "t.json: characters.fox.foot_lock.legs[0][1]: unknown joint 'knee' in Fox.glb"},
      {R"({"legs": [["b_LeftLeg01_015", "b_LeftLeg02_016"]]})", "",
       "t.json: characters.fox.foot_lock.legs[0]: must be [hip, knee, ankle] (3 joint names)"},
      {R"({"reach": 1.5})", "", "t.json: characters.fox.foot_lock.reach: must be in [0.001, 1], got 1.5"},
      {R"({"relase": 0.1})", "", "t.json: characters.fox.foot_lock: unknown key 'relase'"},
      {"", R"({"target": {"agent": 3}, "joint": "b_Head_05"})",
       "t.json: agents[0].look_at.target.agent: agent 3 does not exist (the scene has 1 agents)"},
      {"", R"({"target": {"agent": 0}, "joint": "b_Head_05"})",
       "t.json: agents[0].look_at.target.agent: an agent cannot look at itself"},
      {"", R"({"target": [0, 1, 0], "joint": "head"})", "t.json: agents[0].look_at.joint: unknown joint 'head' in Fox.glb"},
      {"", R"({"target": [0, 1, 0], "joint": "b_Head_05", "forward": [1, 1, 0]})",
       "t.json: agents[0].look_at.forward: [1, 1, 0] has length 1.41421356, not 1 (within 1e-3)"},
      {"", R"({"target": [0, 1, 0], "joint": "b_Head_05", "up": [0, 0, 0]})",
       "t.json: agents[0].look_at.up: is the zero vector"},
      {"", R"({"target": [0, 1, 0], "joint": "b_Head_05", "weight": 1.5})",
       "t.json: agents[0].look_at.weight: 1.5 is not a finite number in [0, 1]"},
      {"", R"({"target": [0, 1, 0], "joint": "b_Head_05", "limit_deg": 200})",
       "t.json: agents[0].look_at.limit_deg: must be in [0, 180], got 200"},
      {"", R"({"joint": "b_Head_05"})", "t.json: agents[0].look_at: missing required key 'target'"},
  };
  for (const auto& c : cases) EXPECT_EQ(parse_error(c.lock, c.look), c.expected);
}

namespace {

// One file agent and a crowd of `count` with a look-at (empty: none).
std::string crowd_text(const std::string& look_at, size_t count = 4) {
  return R"({"format": "vkskin-scene/1", "fps": 30,
    "characters": {"fox": {"model": "Fox.glb", "scale": 0.02, "forward": [0, 0, 1],
      "locomotion": [{"clip": "Walk", "speed": "auto"}], "feet": ["b_LeftFoot02_018", "b_RightFoot02_022"]}},
    "agents": [{"character": "fox", "path": {"type": "polyline", "points": [[0, 0, 0], [4, 0, 0]]}, "speed": {"cruise": 1.0}}],
    "crowd": {"character": "fox", "count": )" +
         std::to_string(count) + R"(, "seed": 5, "area": [8, 8], "path_points": 4, "cruise": [0.8, 1.6])" +
         (look_at.empty() ? "" : ", \"look_at\": " + look_at) + "}}";
}

std::string crowd_error(const std::string& look_at, size_t count = 4) { return error_of(crowd_text(look_at, count)); }

}  // namespace

// The crowd's look-at (docs/ik.md): "next" gives crowd agent i a look-at at crowd agent i + 1
// (wrapping), and the head turns to that agent as it moves; the crowd itself is the one without.
TEST(FootLock, CrowdAgentsLookAtTheNextOne) {
  const scene::Scene plain = scene::parse_scene(crowd_text(""), "t.json", scene_test::models_dir());
  const scene::Scene s = scene::parse_scene(
      crowd_text(R"({"target": "next", "joint": "b_Head_05", "forward": [1, 0, 0], "up": [0, 1, 0], "limit_deg": 60})"),
      "t.json", scene_test::models_dir());
  ASSERT_EQ(s.agents.size(), 5u);
  EXPECT_FALSE(s.agents[0].look_at);  // the file's agent keeps its own (none)
  size_t aimed = 0, limited = 0;
  for (size_t i = 1; i < 5; ++i) {
    ASSERT_TRUE(s.agents[i].look_at && s.agents[i].look_at->agent) << i;
    EXPECT_EQ(*s.agents[i].look_at->agent, i == 4 ? 1u : uint32_t(i + 1));
    EXPECT_EQ(s.agents[i].path.length, plain.agents[i].path.length) << "the look-at draws from the crowd's stream";
    EXPECT_EQ(s.agents[i].speed.cruise, plain.agents[i].speed.cruise);
    EXPECT_EQ(s.agents[i].phase, plain.agents[i].phase);
    for (uint64_t f : {0u, 50u}) {
      const glm::dvec3 target = scene::agent_frame(s, *s.agents[i].look_at->agent, f, 0.0).position;
      expect_aimed_or_limited(head_aim(s, i, f, target), 60.0 * 3.141592653589793 / 180.0, aimed, limited,
                              "agent " + std::to_string(i) + " frame " + std::to_string(f));
    }
  }
  EXPECT_GT(aimed, 0u);
  std::printf("[ crowd look-at ] %zu head frames aimed at the next agent, %zu turned by the 60 degree limit\n", aimed,
              limited);
  // A point and a file agent are targets too.
  const scene::Scene at_agent = scene::parse_scene(crowd_text(R"({"target": {"agent": 0}, "joint": "b_Head_05"})"), "t.json",
                                                   scene_test::models_dir());
  EXPECT_EQ(*at_agent.agents[3].look_at->agent, 0u);
  const scene::Scene at_point = scene::parse_scene(crowd_text(R"({"target": [1, 2, 3], "joint": "b_Head_05"})"), "t.json",
                                                   scene_test::models_dir());
  EXPECT_FALSE(at_point.agents[2].look_at->agent);
  EXPECT_EQ(at_point.agents[2].look_at->point, glm::dvec3(1, 2, 3));
  // Errors name the crowd's field.
  EXPECT_EQ(crowd_error(R"({"target": {"agent": 1}, "joint": "b_Head_05"})"),
            "t.json: crowd.look_at.target.agent: agent 1 is not one of the file's 1 agents (for crowd agents use \"next\")");
  EXPECT_EQ(crowd_error(R"({"target": "nearest", "joint": "b_Head_05"})"),
            "t.json: crowd.look_at.target: must be [x, y, z], {\"agent\": k} or \"next\"");
  EXPECT_EQ(crowd_error(R"({"target": "next", "joint": "b_Head_05"})", 1),
            "t.json: crowd.look_at.target: \"next\" needs a crowd of at least 2 agents");
  EXPECT_EQ(crowd_error(R"({"target": "next", "joint": "head"})"), "t.json: crowd.look_at.joint: unknown joint 'head' in Fox.glb");
  EXPECT_EQ(crowd_error(R"({"target": "next", "joint": "b_Head_05", "weight": 2})"),
            "t.json: crowd.look_at.weight: 2 is not a finite number in [0, 1]");
}

// `follow` (docs/ik.md): where the leg cannot hold P, P moves toward the animated ankle just far
// enough, |P - hip| = reach (l1 + l2), or onto it where it is out of reach itself, instead of the
// release; the ankle still lands on P, and the leg's bones keep their lengths.
TEST(FootLock, FollowKeepsTheLockWithinReach) {
  const scene::Scene s = fox_paths(true);
  const scene::FootLock& lock = *s.characters[0].foot_lock;
  ASSERT_TRUE(lock.follow);
  const size_t agent = 0;
  const io::Asset& asset = s.models[s.characters[0].model];
  std::vector<scene::FootLockState> state = scene::initial_foot_locks(s, agent);
  const scene::PhaseSchedule schedule = scene::phase_schedule(s, agent);
  double phase = s.agents[agent].phase, cruise = 0.0, worst_reach = 0.0, worst_line = 0.0, worst_bone = 0.0, worst_held = 0.0;
  size_t followed = 0, on_ankle = 0;
  for (uint64_t f = 0; f < 240; ++f) {
    const scene::AgentFrame af = scene::agent_frame(s, agent, f, phase);
    const std::vector<scene::FootLockState> before = state;
    std::vector<glm::dmat4> unlocked;
    const scene::AgentPose pose = scene::evaluate_agent_pose_ik(s, af, state, false, &unlocked);
    for (size_t k = 0; k < lock.legs.size(); ++k) {
      const scene::LockLeg& leg = lock.legs[k];
      const glm::dvec3 hip(unlocked[leg.hip][3]), knee(unlocked[leg.knee][3]), ankle(unlocked[leg.ankle][3]);
      const double limit = lock.reach * (glm::distance(hip, knee) + glm::distance(knee, ankle));
      if (state[k].locked) {
        worst_held = std::max(worst_held, glm::distance(glm::dvec3(pose.joint_world[leg.ankle][3]), state[k].target));
      }
      if (state[k].locked && before[k].locked && state[k].target != before[k].target && glm::distance(ankle, hip) > limit) {
        ++on_ankle;  // the animated ankle itself is out of reach: P is it
        EXPECT_EQ(state[k].target, ankle) << "frame " << f;
      } else if (state[k].locked && before[k].locked && state[k].target != before[k].target) {
        ++followed;
        // Held at the reach, on the segment from the old P to the animated ankle.
        worst_reach = std::max(worst_reach, std::abs(glm::distance(state[k].target, hip) - limit) / limit);
        const glm::dvec3 along = ankle - before[k].target, moved = state[k].target - before[k].target;
        worst_line = std::max(worst_line, glm::length(glm::cross(along, moved)) / glm::dot(along, along));
        EXPECT_GT(glm::dot(along, moved), 0.0);
        EXPECT_LE(glm::length(moved), glm::length(along) * (1.0 + 1e-12));
      }
      for (uint32_t j = leg.ankle; j != leg.hip; j = uint32_t(asset.skeleton.parents[j])) {
        const uint32_t p = uint32_t(asset.skeleton.parents[j]);
        const double l0 = glm::distance(glm::dvec3(unlocked[j][3]), glm::dvec3(unlocked[p][3]));
        const double l1 = glm::distance(glm::dvec3(pose.joint_world[j][3]), glm::dvec3(pose.joint_world[p][3]));
        worst_bone = std::max(worst_bone, std::abs(l1 - l0) / l0);
      }
    }
    phase = scene::next_phase(s, agent, schedule, f, phase, cruise);
  }
  EXPECT_GT(followed, 10u);
  EXPECT_LE(worst_reach, 1e-12);
  EXPECT_LE(worst_line, 1e-12);
  EXPECT_LE(worst_bone, 1e-5);
  EXPECT_LE(worst_held, 1e-9);
  // The state reached without stepping is the stepped one (the lock starts at the landing).
  const std::vector<scene::FootLockState> jumped = scene::foot_locks_before(s, agent, 240);
  for (size_t k = 0; k < lock.legs.size(); ++k) {
    EXPECT_EQ(jumped[k].locked, state[k].locked);
    EXPECT_LE(glm::distance(jumped[k].target, state[k].target), 1e-12);
  }
  std::printf("[ follow ] %zu leg frames followed, %zu on the animated ankle; at the reach within %.1e, on the line "
              "within %.1e, bones %.1e, ankle on P %.1e m\n", followed, on_ankle, worst_reach, worst_line, worst_bone, worst_held);
}
