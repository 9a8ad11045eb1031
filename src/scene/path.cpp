// SPDX-License-Identifier: MIT
#include "vkskin/scene/path.hpp"

#include "vkskin/math/curves.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/scene/limits.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace vkskin::scene {

const char* path_type_name(PathType type) {
  switch (type) {
    case PathType::Polyline: return "polyline";
    case PathType::CatmullRom: return "catmull-rom";
    case PathType::Bezier: return "bezier";
  }
  return "?";
}

namespace {

// Refinement of the arc-length table: relative tolerance of a piece against the segment's scale,
// at least 4 pieces per segment (so a rule cannot agree with itself by a symmetry), at most 2^24.
constexpr double kPieceTolerance = 1e-12;
constexpr int kMinDepth = 1;
constexpr int kMaxDepth = 24;
// A horizontal vector is zero below this fraction of its segment's size.
constexpr double kZeroDirection = 1e-12;

double speed(const BezierSegment& b, double u) {
  return glm::length(cubic_bezier_derivative(b[0], b[1], b[2], b[3], u));
}

double piece_length(const BezierSegment& b, double u0, double u1) {
  return gauss_legendre_8([&b](double u) { return speed(b, u); }, u0, u1);
}

double polygon_length(const BezierSegment& b) {
  return glm::distance(b[0], b[1]) + glm::distance(b[1], b[2]) + glm::distance(b[2], b[3]);
}

void refine(Path& path, uint32_t segment, double a, double b, double whole, double tolerance, int depth) {
  const BezierSegment& seg = path.segments[segment];
  const double m = 0.5 * (a + b);
  const double left = piece_length(seg, a, m);
  const double right = piece_length(seg, m, b);
  const bool resolved = std::abs(left + right - whole) <= tolerance;
  if (depth >= kMaxDepth || (depth >= kMinDepth && resolved)) {
    // Both halves are kept: each is far more accurate than the estimate |left + right - whole|.
    for (const auto& [u0, u1, len] : {std::tuple{a, m, left}, std::tuple{m, b, right}}) {
      const double before = path.piece_end_length.empty() ? 0.0 : path.piece_end_length.back();
      path.piece_segment.push_back(segment);
      path.piece_u0.push_back(u0);
      path.piece_u1.push_back(u1);
      path.piece_end_length.push_back(before + len);
    }
    return;
  }
  refine(path, segment, a, m, left, 0.5 * tolerance, depth + 1);
  refine(path, segment, m, b, right, 0.5 * tolerance, depth + 1);
}

glm::dvec2 horizontal(const glm::dvec3& v) { return {v.x, v.z}; }

bool segment_is_still(const BezierSegment& b, double scale) {
  for (int i = 1; i < 4; ++i) {
    if (glm::length(horizontal(b[i] - b[0])) > kZeroDirection * scale) return false;
  }
  return true;
}

// The direction of travel at u from the derivatives (see travel_direction): behind the point along
// the travel (from_ahead false) or ahead of it. Zero where every derivative's horizontal part is.
glm::dvec2 derivative_direction(const BezierSegment& b, double u, int direction, bool from_ahead) {
  const double zero = kZeroDirection * std::max(polygon_length(b), std::numeric_limits<double>::min());
  const glm::dvec2 d1 = horizontal(cubic_bezier_derivative(b[0], b[1], b[2], b[3], u)) * double(direction);
  if (glm::length(d1) > zero) return glm::normalize(d1);
  // Taylor: c'(u0 -+ e) = -+ e c'' + e^2 / 2 c'''; the travel direction is direction * c'.
  const double second_sign = from_ahead ? 1.0 : -1.0;
  const glm::dvec2 d2 = horizontal(cubic_bezier_second_derivative(b[0], b[1], b[2], b[3], u)) * second_sign;
  if (glm::length(d2) > zero) return glm::normalize(d2);
  const glm::dvec2 d3 = horizontal(cubic_bezier_third_derivative<glm::dvec3, double>(b[0], b[1], b[2], b[3])) *
                        double(direction);
  if (glm::length(d3) > zero) return glm::normalize(d3);
  return {0.0, 0.0};
}

std::vector<BezierSegment> make_segments(const PathSpec& spec) {
  const std::vector<glm::dvec3>& p = spec.points;
  const size_t n = p.size();
  std::vector<BezierSegment> segs;
  switch (spec.type) {
    case PathType::Polyline: {
      const size_t count = spec.closed ? n : n - 1;
      for (size_t k = 0; k < count; ++k) {
        const glm::dvec3 a = p[k], b = p[(k + 1) % n];
        segs.push_back({a, a + (b - a) / 3.0, a + (b - a) * (2.0 / 3.0), b});
      }
      break;
    }
    case PathType::CatmullRom: {
      const long m = long(n);
      auto point = [&](long k) -> glm::dvec3 {
        if (spec.closed) return p[size_t(((k % m) + m) % m)];
        if (k < 0) return p[0] * 2.0 - p[1];
        if (k >= m) return p[size_t(m - 1)] * 2.0 - p[size_t(m - 2)];
        return p[size_t(k)];
      };
      const long count = spec.closed ? m : m - 1;
      for (long k = 0; k < count; ++k) {
        const glm::dvec3 p0 = point(k - 1), p1 = point(k), p2 = point(k + 1), p3 = point(k + 2);
        segs.push_back({p1, p1 + (p2 - p0) / 6.0, p2 - (p3 - p1) / 6.0, p2});
      }
      break;
    }
    case PathType::Bezier:
      for (size_t k = 0; k + 3 < n; k += 3) segs.push_back({p[k], p[k + 1], p[k + 2], p[k + 3]});
      break;
  }
  return segs;
}

}  // namespace

Path build_path(PathSpec spec) {
  const size_t n = spec.points.size();
  if (n < 2) throw Error("points", "needs at least 2 points, got " + std::to_string(n));
  if (n > kMaxPathPoints) {
    throw Error("points", std::to_string(n) + " points, more than SPEC 10's limit of " + std::to_string(kMaxPathPoints));
  }
  for (size_t i = 0; i < n; ++i) {
    const glm::dvec3& q = spec.points[i];
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) {
      throw Error("points[" + std::to_string(i) + "]", "is not finite");
    }
    if (!(glm::length(q) <= kMaxCoordinate)) {
      throw Error("points[" + std::to_string(i) + "]", "is farther than SPEC 10's limit of 1e7 m from the origin");
    }
  }
  if (spec.type == PathType::Bezier) {
    if (n % 3 != 1) {
      throw Error("points", "a bezier path needs 3n + 1 control points, got " + std::to_string(n));
    }
    if (spec.closed) throw Error("closed", "a bezier path cannot be closed");
  }
  if (spec.closed && n < 3) throw Error("closed", "a closed path needs at least 3 points, got " + std::to_string(n));

  Path path;
  path.segments = make_segments(spec);
  path.spec = std::move(spec);
  double scale = 0.0;
  for (const BezierSegment& b : path.segments) scale += polygon_length(b);
  if (!std::isfinite(scale)) throw Error("points", "the path's length is not finite (points too far apart)");
  if (!(scale > 0.0)) throw Error("points", "the path has zero length");
  for (uint32_t s = 0; s < path.segments.size(); ++s) {
    path.segment_first_piece.push_back(uint32_t(path.piece_end_length.size()));
    const double seg_scale = polygon_length(path.segments[s]);
    if (seg_scale == 0.0) {
      // A zero-length segment (repeated points) is one piece of length 0.
      const double before = path.piece_end_length.empty() ? 0.0 : path.piece_end_length.back();
      path.piece_segment.push_back(s);
      path.piece_u0.push_back(0.0);
      path.piece_u1.push_back(1.0);
      path.piece_end_length.push_back(before);
      continue;
    }
    refine(path, s, 0.0, 1.0, piece_length(path.segments[s], 0.0, 1.0), kPieceTolerance * seg_scale, 0);
  }
  // A crowd holds many tables: no capacity slack from push_back.
  path.piece_segment.shrink_to_fit();
  path.piece_u0.shrink_to_fit();
  path.piece_u1.shrink_to_fit();
  path.piece_end_length.shrink_to_fit();
  path.length = path.piece_end_length.back();
  if (!std::isfinite(path.length)) throw Error("points", "the path's length is not finite (points too far apart)");
  if (!(path.length >= kMinPathLength && path.length <= kMaxPathLength)) {
    char text[96];
    std::snprintf(text, sizeof text, "the path is %.9g m long, outside SPEC 10's limits [0.001, 1e7] m", path.length);
    throw Error("points", text);
  }

  // Directions for segments without horizontal motion (see Path::still_*).
  const size_t count = path.segments.size();
  std::vector<char> still(count);
  for (size_t s = 0; s < count; ++s) still[s] = segment_is_still(path.segments[s], scale);
  path.still_forward.assign(count, glm::dvec2(0.0));
  path.still_backward.assign(count, glm::dvec2(0.0));
  glm::dvec2 behind(0.0);  // forward travel: exit direction of the last moving segment so far
  for (size_t s = 0; s < count; ++s) {
    if (still[s]) {
      path.still_forward[s] = behind;
    } else {
      behind = derivative_direction(path.segments[s], 1.0, 1, false);
    }
  }
  glm::dvec2 ahead(0.0);  // backward travel: the direction at u = 0 of the next moving segment
  for (size_t s = count; s-- > 0;) {
    if (still[s]) {
      path.still_backward[s] = ahead;
    } else {
      ahead = derivative_direction(path.segments[s], 0.0, -1, false);
    }
  }
  // Before any moving segment: the first direction ahead.
  glm::dvec2 first_ahead(0.0);
  for (size_t s = 0; s < count; ++s) {
    if (!still[s]) {
      first_ahead = derivative_direction(path.segments[s], 0.0, 1, true);
      break;
    }
  }
  glm::dvec2 last_ahead(0.0);
  for (size_t s = count; s-- > 0;) {
    if (!still[s]) {
      last_ahead = derivative_direction(path.segments[s], 1.0, -1, true);
      break;
    }
  }
  for (size_t s = 0; s < count; ++s) {
    if (still[s] && path.still_forward[s] == glm::dvec2(0.0)) path.still_forward[s] = first_ahead;
    if (still[s] && path.still_backward[s] == glm::dvec2(0.0)) path.still_backward[s] = last_ahead;
  }
  return path;
}

size_t path_bytes(const Path& path) {
  return path.spec.points.capacity() * sizeof(glm::dvec3) + path.segments.capacity() * sizeof(BezierSegment) +
         (path.piece_segment.capacity() + path.segment_first_piece.capacity()) * sizeof(uint32_t) +
         (path.piece_u0.capacity() + path.piece_u1.capacity() + path.piece_end_length.capacity()) * sizeof(double) +
         (path.still_forward.capacity() + path.still_backward.capacity()) * sizeof(glm::dvec2);
}

PathLocation locate(const Path& path, double distance) {
  const size_t pieces = path.piece_end_length.size();
  if (!(distance > 0.0)) return {0, 0.0};
  if (distance >= path.length) return {uint32_t(path.segments.size() - 1), 1.0};
  // First piece ending at or beyond the distance.
  const size_t i = size_t(std::lower_bound(path.piece_end_length.begin(), path.piece_end_length.end(), distance) -
                          path.piece_end_length.begin());
  const size_t k = std::min(i, pieces - 1);
  const uint32_t s = path.piece_segment[k];
  const BezierSegment& seg = path.segments[s];
  const double start = k == 0 ? 0.0 : path.piece_end_length[k - 1];
  const double target = distance - start;
  double lo = path.piece_u0[k], hi = path.piece_u1[k];
  const double len = path.piece_end_length[k] - start;
  if (!(len > 0.0)) return {s, lo};
  double u = lo + (hi - lo) * std::clamp(target / len, 0.0, 1.0);
  const double tolerance = 1e-14 * path.length;
  for (int iter = 0; iter < 60; ++iter) {
    const double f = piece_length(seg, path.piece_u0[k], u) - target;
    if (std::abs(f) <= tolerance) break;
    (f < 0.0 ? lo : hi) = u;
    const double v = speed(seg, u);
    double next = v > 0.0 ? u - f / v : 0.5 * (lo + hi);
    // A Newton step leaving the bracket bisects instead (near a cusp the speed vanishes).
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    u = next;
    if (hi - lo <= 4.0 * std::numeric_limits<double>::epsilon()) break;
  }
  return {s, u};
}

double length_to(const Path& path, PathLocation where) {
  const uint32_t s = std::min<uint32_t>(where.segment, uint32_t(path.segments.size() - 1));
  const double u = std::clamp(where.u, 0.0, 1.0);
  const uint32_t first = path.segment_first_piece[s];
  const uint32_t end =
      s + 1 < path.segments.size() ? path.segment_first_piece[s + 1] : uint32_t(path.piece_end_length.size());
  uint32_t k = first;
  while (k + 1 < end && path.piece_u1[k] < u) ++k;
  const double start = k == 0 ? 0.0 : path.piece_end_length[k - 1];
  if (path.piece_end_length[k] == start) return start;
  return start + piece_length(path.segments[s], path.piece_u0[k], u);
}

glm::dvec3 path_position(const Path& path, PathLocation where) {
  const BezierSegment& b = path.segments[where.segment];
  return cubic_bezier(b[0], b[1], b[2], b[3], where.u);
}

glm::dvec3 path_tangent(const Path& path, PathLocation where) {
  const BezierSegment& b = path.segments[where.segment];
  return cubic_bezier_derivative(b[0], b[1], b[2], b[3], where.u);
}

glm::dvec2 travel_direction(const Path& path, PathLocation where, int direction, bool at_start) {
  const BezierSegment& b = path.segments[where.segment];
  const glm::dvec2 d = derivative_direction(b, where.u, direction, at_start);
  if (d != glm::dvec2(0.0)) return d;
  return direction >= 0 ? path.still_forward[where.segment] : path.still_backward[where.segment];
}

}  // namespace vkskin::scene
