// SPDX-License-Identifier: MIT
// Paths of a scene (SPEC 10) and their arc-length reparameterization, as plain data.
//
// Every path type becomes a list of cubic Bezier segments (control points b0..b3, parameter u in
// [0, 1]), so position, tangent and the arc-length table have one implementation:
//  - polyline: segment k is the straight line p_k -> p_k+1 with control points at 1/3 and 2/3,
//    so u is proportional to length and the table is exact;
//  - catmull-rom (uniform): segment k is the Hermite segment p_k -> p_k+1 with tangents
//    (p_k+1 - p_k-1) / 2 and (p_k+2 - p_k) / 2, written in Bezier form; an open path uses the
//    phantom ends p_-1 = 2 p_0 - p_1 and p_n = 2 p_n-1 - p_n-2, a closed one wraps the indices;
//  - bezier: 3n + 1 control points, segment k uses points 3k .. 3k + 3 (never closed).
// A closed polyline or Catmull-Rom has one more segment, p_n-1 -> p_0.
//
// Arc length: each segment is cut adaptively (at least 4 pieces) until an 8-point Gauss-Legendre
// rule over a piece agrees with the rule over its two halves to 1e-12 of the segment's scale (its
// control polygon's length, halved with each cut), and the table keeps the cumulative length at each piece's end. distance ->
// parameter is a binary search over the table, then safeguarded Newton on the piece with the same
// rule for the partial length: |length(0, u(d)) - d| <= 1e-6 L holds with a wide margin (the
// tests measure about 1e-14 L against an independent adaptive Simpson integration).
#pragma once

#include <glm/glm.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace vkskin::scene {

enum class PathType : uint8_t { Polyline = 0, CatmullRom = 1, Bezier = 2 };
const char* path_type_name(PathType type);  ///< "polyline", "catmull-rom", "bezier"

/// What a scene file says about a path.
struct PathSpec {
  PathType type = PathType::Polyline;
  std::vector<glm::dvec3> points;  ///< metres, ground frame (+Y up)
  bool closed = false;             ///< polyline and catmull-rom only
};

using BezierSegment = std::array<glm::dvec3, 4>;

/// A path ready for distance queries. Plain data: build_path() fills it, the functions below read it.
struct Path {
  PathSpec spec;
  std::vector<BezierSegment> segments;
  /// Arc-length table over all segments: piece i spans parameter [piece_u0[i], piece_u1[i]] of
  /// segment piece_segment[i]; piece_end_length[i] is the path length from the start to its end.
  std::vector<uint32_t> piece_segment;
  std::vector<uint32_t> segment_first_piece;  ///< per segment, its first piece
  std::vector<double> piece_u0;
  std::vector<double> piece_u1;
  std::vector<double> piece_end_length;
  /// Per segment, the horizontal unit direction taken where the horizontal tangent is zero all
  /// through a segment (a vertical or zero-length piece): forward travel keeps the last non-zero
  /// direction behind it (or, before any, the first one ahead); backward travel the same, mirrored.
  std::vector<glm::dvec2> still_forward;
  std::vector<glm::dvec2> still_backward;
  double length = 0.0;
};

/// Checks the spec (at least 2 finite points, 3n + 1 for bezier, closed only for polyline and
/// catmull-rom with at least 3 points, non-zero length) and builds the table. Throws vkskin::Error
/// whose item is "points" or "closed" (the caller prefixes where the path is).
Path build_path(PathSpec spec);

/// Where on the path: segment index and parameter u in [0, 1].
struct PathLocation {
  uint32_t segment = 0;
  double u = 0.0;
};

/// Heap bytes the path holds (its vectors' capacities), for the parser's memory bound.
size_t path_bytes(const Path& path);

/// u(d), d clamped to [0, length]. O(log pieces) + a few Newton steps; no allocation.
PathLocation locate(const Path& path, double distance);
/// length(0, location): the inverse of locate() (used by the tests and the accuracy check).
double length_to(const Path& path, PathLocation where);

glm::dvec3 path_position(const Path& path, PathLocation where);
glm::dvec3 path_tangent(const Path& path, PathLocation where);  ///< d position / d u

/// The horizontal unit direction of travel (x, z) at a location, travelling forward (direction +1)
/// or backward (-1) along the path (SPEC 10 heading): the tangent's horizontal part; where it is
/// zero (below 1e-12 of the segment's size) the limit of the direction just behind along the
/// travel (from the tangent's higher derivatives), else the segment's still_* direction. At the
/// very start of a forward path (d = 0 with a zero tangent) the first direction ahead is used.
glm::dvec2 travel_direction(const Path& path, PathLocation where, int direction, bool at_start);

}  // namespace vkskin::scene
