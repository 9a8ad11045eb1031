// SPDX-License-Identifier: MIT
// Paths and arc length (SPEC 10) against closed forms and an independent integration.
#include "vkskin/math/curves.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/scene/path.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

using namespace vkskin;
using namespace vkskin::scene;

namespace {

Path make(PathType type, std::vector<glm::dvec3> points, bool closed = false) {
  return build_path(PathSpec{type, std::move(points), closed});
}

// |length(0, u(d)) - d| / L over `samples` distances, the length measured by the math layer's
// adaptive Simpson table over the path's segments (another rule, another code path).
double worst_arc_length_error(const Path& path, int samples = 2000) {
  const double n = double(path.segments.size());
  auto position = [&path](double s) {
    const uint32_t k = std::min(uint32_t(s), uint32_t(path.segments.size() - 1));
    return path_position(path, {k, s - k});
  };
  auto derivative = [&path](double s) {
    const uint32_t k = std::min(uint32_t(s), uint32_t(path.segments.size() - 1));
    return path_tangent(path, {k, s - k});
  };
  const ArcLengthTable ref(position, derivative, 0.0, n, int(path.segments.size()) * 32, 1e-14);
  EXPECT_NEAR(ref.total_length(), path.length, 1e-10 * path.length);
  double worst = 0.0;
  for (int i = 0; i <= samples; ++i) {
    const double d = path.length * i / samples;
    const PathLocation at = locate(path, d);
    const double got = ref.length_at(at.segment + at.u);
    worst = std::max(worst, std::abs(got - d) / path.length);
    // The table's own inverse agrees too.
    EXPECT_NEAR(length_to(path, at), d, 1e-9 * path.length);
  }
  return worst;
}

TEST(ScenePath, StraightPolylineIsExact) {
  const Path p = make(PathType::Polyline, {{0, 0, 0}, {3, 0, 4}, {3, 0, 10}});
  EXPECT_NEAR(p.length, 11.0, 1e-14);
  const glm::dvec3 at = path_position(p, locate(p, 2.5));
  EXPECT_NEAR(at.x, 1.5, 1e-14);
  EXPECT_NEAR(at.z, 2.0, 1e-14);
  const glm::dvec3 at2 = path_position(p, locate(p, 8.0));
  EXPECT_NEAR(at2.x, 3.0, 1e-14);
  EXPECT_NEAR(at2.z, 7.0, 1e-13);
  EXPECT_EQ(path_position(p, locate(p, 11.0)), glm::dvec3(3, 0, 10));
  EXPECT_EQ(path_position(p, locate(p, -1.0)), glm::dvec3(0, 0, 0));
}

TEST(ScenePath, CatmullRomThroughEvenCollinearPointsIsAStraightLine) {
  // Equally spaced collinear points (the phantom ends continue the spacing): uniform speed.
  const Path p = make(PathType::CatmullRom, {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}});
  EXPECT_NEAR(p.length, 3.0, 1e-14);
  for (double d : {0.1, 0.7, 1.5, 2.25, 2.999}) EXPECT_NEAR(path_position(p, locate(p, d)).x, d, 1e-13) << d;
  // Two points: the phantom ends make the segment the straight line at constant speed.
  const Path two = make(PathType::CatmullRom, {{1, 0, 1}, {4, 0, 5}});
  EXPECT_NEAR(two.length, 5.0, 1e-14);
}

TEST(ScenePath, CatmullRomSegmentsEqualTheMathLayersSpline) {
  const std::vector<glm::dvec3> pts = {{0, 0, 0}, {2, 1, 3}, {5, 0, 2}, {6, 0.5, -1}, {9, 0, 0}};
  const Path p = make(PathType::CatmullRom, pts);
  const CatmullRomSpline spline(pts);  // phantom ends reflected through the ends, as SPEC 10
  ASSERT_EQ(p.segments.size(), 4u);
  for (int i = 0; i <= 100; ++i) {
    const double s = 4.0 * i / 100.0;
    const uint32_t k = std::min(uint32_t(s), 3u);
    const glm::dvec3 a = path_position(p, {k, s - k});
    const glm::dvec3 b = spline.position(s);
    EXPECT_LT(glm::length(a - b), 1e-14) << s;
    EXPECT_LT(glm::length(path_tangent(p, {k, s - k}) - spline.derivative(s)), 1e-13) << s;
  }
}

TEST(ScenePath, ClosedCatmullRomCircleLengthWithinTheKnownBound) {
  // n points on a circle of radius r, spacing theta = 2 pi / n. The uniform Catmull-Rom curve
  // between them stays inside the circle and reaches furthest in at the segment midpoints:
  // radius there (9 cos(theta/2) - cos(3 theta/2)) / 8 r = r (1 - 3 theta^4 / 128 + O(theta^6)).
  // Both curves are convex and nested, so (Cauchy) 2 pi r_mid <= L <= 2 pi r.
  const double r = 7.0;
  for (int n : {6, 8, 16, 64}) {
    std::vector<glm::dvec3> pts;
    for (int k = 0; k < n; ++k) {
      const double a = 2.0 * std::numbers::pi * k / n;
      pts.emplace_back(r * std::cos(a), 0.0, r * std::sin(a));
    }
    const Path p = make(PathType::CatmullRom, pts, true);
    ASSERT_EQ(p.segments.size(), size_t(n));
    const double theta = 2.0 * std::numbers::pi / n;
    const double r_mid = r * (9.0 * std::cos(theta / 2) - std::cos(1.5 * theta)) / 8.0;
    // The curve really lies between the two circles.
    for (uint32_t s = 0; s < p.segments.size(); ++s) {
      for (int i = 0; i <= 20; ++i) {
        const glm::dvec3 q = path_position(p, {s, i / 20.0});
        const double rad = std::hypot(q.x, q.z);
        EXPECT_LE(rad, r * (1 + 1e-14));
        EXPECT_GE(rad, r_mid * (1 - 1e-14));
      }
    }
    EXPECT_LE(p.length, 2.0 * std::numbers::pi * r) << n;
    EXPECT_GE(p.length, 2.0 * std::numbers::pi * r_mid) << n;
    std::printf("[ circle ] n = %2d: L / (2 pi r) - 1 = %.3e (bound %.3e)\n", n, p.length / (2 * std::numbers::pi * r) - 1,
                r_mid / r - 1);
  }
}

TEST(ScenePath, ArcLengthReparameterizationMeetsSpecAccuracy) {
  double worst = 0.0;
  const std::vector<Path> paths = {
      make(PathType::CatmullRom, {{-3, 0, -2}, {0, 0, -4}, {3, 0.4, -2}, {5, 0.2, -5}}),
      make(PathType::CatmullRom, {{6, 0, 6}, {8, 0, 7.5}, {9, 0, 5}, {7, 0, 4}}, true),
      make(PathType::Bezier, {{-6, 0, 2}, {-6, 0, 3.5}, {-4.5, 0, 4}, {-3.5, 0, 4}, {-2.5, 0, 4}, {-2, 0, 3}, {-2.5, 0, 2}}),
      // A cusp (the speed vanishes inside the segment) and a tight loop.
      make(PathType::Bezier, {{0, 0, 0}, {3, 0, 3}, {0, 0, 3}, {3, 0, 0}}),
      make(PathType::Bezier, {{0, 0, 0}, {10, 0, 10}, {-10, 0, 10}, {0.5, 0, 0}}),
      // Very uneven spacing and a repeated point (a zero-length segment).
      make(PathType::CatmullRom, {{0, 0, 0}, {0.01, 0, 0}, {50, 0, 3}, {50, 0, 3}, {51, 2, 3}}),
      make(PathType::Polyline, {{0, 0, 0}, {4, 0, 0}, {4, 0, 3}, {1, 0, 5}}),
  };
  for (const Path& p : paths) {
    const double e = worst_arc_length_error(p);
    EXPECT_LE(e, 1e-6);  // SPEC 10
    worst = std::max(worst, e);
  }
  std::printf("[ arc length ] worst |length(0, u(d)) - d| / L = %.2e over %zu paths\n", worst, paths.size());
  EXPECT_LE(worst, 1e-10);  // what the table achieves, with a margin
}

TEST(ScenePath, HeadingDirectionFollowsTheHorizontalTangent) {
  const Path p = make(PathType::Polyline, {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {1, 2, 1}, {1, 2, 4}});
  // +x, +z, then a vertical segment (no horizontal tangent: the last direction, +z, is kept), +z.
  EXPECT_LT(glm::length(travel_direction(p, locate(p, 0.5), 1, false) - glm::dvec2(1, 0)), 1e-15);
  EXPECT_LT(glm::length(travel_direction(p, locate(p, 1.5), 1, false) - glm::dvec2(0, 1)), 1e-15);
  EXPECT_LT(glm::length(travel_direction(p, locate(p, 3.0), 1, false) - glm::dvec2(0, 1)), 1e-15);
  EXPECT_LT(glm::length(travel_direction(p, locate(p, 5.0), 1, false) - glm::dvec2(0, 1)), 1e-15);
  // Backwards (a pingpong return): reversed, and on the vertical part the direction of the
  // segment travelled just before it (the last one, reversed).
  EXPECT_LT(glm::length(travel_direction(p, locate(p, 5.0), -1, false) - glm::dvec2(0, -1)), 1e-15);
  EXPECT_LT(glm::length(travel_direction(p, locate(p, 3.0), -1, false) - glm::dvec2(0, -1)), 1e-15);
  EXPECT_LT(glm::length(travel_direction(p, locate(p, 0.5), -1, false) - glm::dvec2(-1, 0)), 1e-15);
  // Between a +x and a -x segment, a vertical one: forward keeps +x, backward keeps +x too (the
  // reversed -x segment travelled just before it).
  const Path zig = make(PathType::Polyline, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}});
  EXPECT_LT(glm::length(travel_direction(zig, locate(zig, 1.5), 1, false) - glm::dvec2(1, 0)), 1e-15);
  EXPECT_LT(glm::length(travel_direction(zig, locate(zig, 1.5), -1, false) - glm::dvec2(1, 0)), 1e-15);

  // Starting vertically: the first direction ahead.
  const Path up = make(PathType::Polyline, {{0, 0, 0}, {0, 1, 0}, {0, 1, -3}});
  EXPECT_LT(glm::length(travel_direction(up, locate(up, 0.0), 1, true) - glm::dvec2(0, -1)), 1e-15);
  EXPECT_LT(glm::length(travel_direction(up, locate(up, 0.5), 1, false) - glm::dvec2(0, -1)), 1e-15);

  // A Bezier whose first control point repeats: zero tangent at the start; the direction ahead is
  // that of c''(0) = 6 (b2 - 2 b1 + b0) = (6, 0, 6).
  const Path b = make(PathType::Bezier, {{0, 0, 0}, {0, 0, 0}, {1, 0, 1}, {3, 0, 1}});
  const glm::dvec2 d0 = travel_direction(b, locate(b, 0.0), 1, true);
  EXPECT_NEAR(d0.x, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(d0.y, std::sqrt(0.5), 1e-15);
  // Elsewhere the tangent itself: at the end c'(1) = 3 (b3 - b2) = (6, 0, 0).
  const glm::dvec2 d1 = travel_direction(b, locate(b, b.length), 1, false);
  EXPECT_NEAR(d1.x, 1.0, 1e-15);
  EXPECT_NEAR(d1.y, 0.0, 1e-15);
}

TEST(ScenePath, BadSpecsAreErrors) {
  auto problem = [](PathSpec spec) -> std::string {
    try {
      build_path(std::move(spec));
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(problem({PathType::Polyline, {{0, 0, 0}}, false}), "points: needs at least 2 points, got 1");
  EXPECT_EQ(problem({PathType::Bezier, {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}, {4, 0, 0}}, false}),
            "points: a bezier path needs 3n + 1 control points, got 5");
  EXPECT_EQ(problem({PathType::Bezier, {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}}, true}),
            "closed: a bezier path cannot be closed");
  EXPECT_EQ(problem({PathType::Polyline, {{0, 0, 0}, {1, 0, 0}}, true}), "closed: a closed path needs at least 3 points, got 2");
  EXPECT_EQ(problem({PathType::CatmullRom, {{1, 2, 3}, {1, 2, 3}}, false}), "points: the path has zero length");
  EXPECT_EQ(problem({PathType::Polyline, {{0, 0, 0}, {NAN, 0, 0}}, false}), "points[1]: is not finite");
}

}  // namespace
