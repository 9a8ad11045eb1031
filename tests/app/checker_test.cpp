// SPDX-License-Identifier: MIT
// The one SPEC 6 checker (gpu/conformance.hpp) that gpu::run_conformance, `vkskin conform` and
// `crowd --check` share: a NaN or an Inf in any quantity, on either side, fails, and no report
// then prints PASS or a non-finite number.
#include "vkskin/runtime/compare.hpp"
#include "vkskin/gpu/conformance.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace vkskin {
namespace {

constexpr double kBad[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity()};

enum class Quantity { Joints, Positions, Normals };
enum class Side { Result, Reference };
const char* name(Quantity q) { return q == Quantity::Joints ? "joints" : q == Quantity::Positions ? "positions" : "normals"; }

io::Asset small_asset() {
  io::Asset asset;
  asset.file_name = "small.glb";
  SkinnedMesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  asset.meshes.push_back(mesh);
  return asset;
}

vkskin::AssetPose small_pose() {
  vkskin::AssetPose pose;
  pose.node_world = {glm::dmat4(1.0), glm::translate(glm::dmat4(1.0), glm::dvec3(1, 2, 3))};
  vkskin::PrimitiveResult primitive;
  primitive.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  primitive.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  pose.primitives.push_back(primitive);
  return pose;
}

// Puts `value` into one component of the quantity, on the pose given.
void inject(vkskin::AssetPose& pose, Quantity q, double value) {
  if (q == Quantity::Joints) pose.node_world[1][3][1] = value;
  if (q == Quantity::Positions) pose.primitives[0].positions[2].y = value;
  if (q == Quantity::Normals) pose.primitives[0].normals[1].z = value;
}

std::string printed(const vkskin::ConformanceReport& report) {
  std::FILE* f = std::tmpfile();
  report.print(f);
  std::rewind(f);
  std::string text;
  for (int c; (c = std::fgetc(f)) != EOF;) text += char(c);
  std::fclose(f);
  return text;
}

TEST(Checker, CleanPosesPass) {
  const io::Asset asset = small_asset();
  vkskin::ConformanceReport report;
  vkskin::compare_pose(asset, small_pose(), small_pose(), "case", report);
  EXPECT_TRUE(report.pass());
  EXPECT_TRUE(report.finite());
  EXPECT_NE(printed(report).find("result: PASS"), std::string::npos);
}

TEST(Checker, NonFiniteInAnyQuantityOnEitherSideFails) {
  const io::Asset asset = small_asset();
  for (Quantity q : {Quantity::Joints, Quantity::Positions, Quantity::Normals}) {
    for (Side side : {Side::Result, Side::Reference}) {
      for (double bad : kBad) {
        SCOPED_TRACE(std::string(name(q)) + (side == Side::Result ? " result " : " reference ") + std::to_string(bad));
        vkskin::AssetPose gpu = small_pose(), cpu = small_pose();
        inject(side == Side::Result ? gpu : cpu, q, bad);
        vkskin::ConformanceReport report;
        vkskin::compare_pose(asset, gpu, cpu, "case", report);
        EXPECT_FALSE(report.pass());
        EXPECT_FALSE(report.finite());
        EXPECT_NE(report.non_finite_problem().find("not finite"), std::string::npos);
        const std::string text = printed(report);
        EXPECT_EQ(text.find("PASS"), std::string::npos) << text;
        EXPECT_NE(text.find("result: FAIL"), std::string::npos) << text;
        for (const char* word : {"inf", "nan"}) EXPECT_EQ(text.find(word), std::string::npos) << text;
        const gpu::QuantityError& e =
            q == Quantity::Joints ? report.joints : q == Quantity::Positions ? report.positions : report.normals;
        EXPECT_FALSE(e.pass());
        EXPECT_GE(e.non_finite, 1u);  // a non-finite reference translation fails every joint
        // The same value on both sides fails too: inf - inf is NaN, NaN == NaN is false.
        inject(side == Side::Result ? cpu : gpu, q, bad);
        vkskin::ConformanceReport both;
        vkskin::compare_pose(asset, gpu, cpu, "case", both);
        EXPECT_FALSE(both.pass());
      }
    }
  }
}

TEST(Checker, LibraryFunctionsFailNonFiniteValues) {
  for (double bad : kBad) {
    SCOPED_TRACE(bad);
    EXPECT_EQ(gpu::component_error(bad, 1.0), INFINITY);
    EXPECT_EQ(gpu::component_error(1.0, bad), INFINITY);
    EXPECT_EQ(gpu::component_error(bad, bad), INFINITY);
    // A non-finite error or tolerance is never skipped, even after finite items.
    for (int which = 0; which < 2; ++which) {
      gpu::QuantityError q;
      q.add(1e-9, 1e-4, 0, 0);
      q.add(which == 0 ? bad : 0.0, which == 0 ? 1e-4 : bad, 0, 1);
      q.add(1e-9, 1e-4, 0, 2);
      EXPECT_FALSE(q.pass());
      EXPECT_EQ(q.non_finite, 1u);
      EXPECT_EQ(q.worst_item, 1u);
      EXPECT_EQ(gpu::describe_max_mean(q).find("inf"), std::string::npos);
    }
    // The reference pose's own translation sets the joint tolerance: non-finite fails every joint.
    glm::dmat4 m(1.0);
    m[3][0] = bad;
    const std::vector<glm::dmat4> ref = {glm::dmat4(1.0), m}, res = {glm::dmat4(1.0), glm::dmat4(1.0)};
    gpu::QuantityError joints;
    gpu::compare_joints(joints, ref, res, 0);
    EXPECT_FALSE(joints.pass());
    gpu::QuantityError reversed;
    gpu::compare_joints(reversed, res, ref, 0);
    EXPECT_FALSE(reversed.pass());
  }
  // Items missing on one side are failures, not skipped.
  gpu::QuantityError missing;
  const std::vector<glm::dvec3> two = {{0, 0, 0}, {1, 1, 1}}, one = {{0, 0, 0}};
  gpu::compare_vectors(missing, two, one, 1e-4, 0);
  EXPECT_FALSE(missing.pass());
  // A finite error beyond the tolerance fails; within passes.
  gpu::QuantityError within, beyond;
  within.add(0.9e-4, 1e-4, 0, 0);
  beyond.add(1.1e-4, 1e-4, 0, 0);
  EXPECT_TRUE(within.pass());
  EXPECT_FALSE(beyond.pass());
}

}  // namespace
}  // namespace vkskin
