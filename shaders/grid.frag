// SPDX-License-Identifier: MIT
#version 450
#extension GL_GOOGLE_include_directive : require
#include "render.glsl"
#include "grid.glsl"
// The ground y = 0, fixed in the world: what a pixel shows depends only on the camera and the
// point its ray meets, never on what else is drawn. Lines every 10^k world units for every k,
// each level weighted by how many pixels apart its lines are on screen (none below MIN_PIXELS,
// full from FULL_PIXELS), so that dense levels fade out instead of aliasing and the ground's mean
// brightness does not depend on the scale; towards the horizon the ground fades into the
// background by the ray's elevation.
layout(location = 0) noperspective in vec3 ray;
layout(location = 0) out vec4 out_color;

const float MIN_PIXELS = 4.0;
const float FULL_PIXELS = 100.0;
const float LINE_DARKNESS = 0.45;  // the strongest lines: 0.55 x the ground colour
const float HAZE_START = 0.15;     // sine of the elevation below which the ground fades
const float HAZE_END = 0.02;       // and where only the background is left
const float ONE_BELOW = 0.99999994;  // the largest float below 1: always in front of the clear

// Anti-aliased lines at the multiples of `spacing` along x and z, about two pixels wide (distance
// to the nearest line in units of the footprint of a pixel).
float line_coverage(vec2 xz, vec2 footprint, float spacing) {
  const vec2 width = max(footprint / spacing, vec2(1e-30));
  const vec2 d = abs(fract(xz / spacing - 0.5) - 0.5) / width;
  return 1.0 - min(min(d.x, d.y), 1.0);
}

void main() {
  // ray's component along the view direction is 1: t is the view depth of the hit.
  const float t = -pc.eye.y / ray.y;
  const vec2 xz = pc.eye.xz + t * ray.xz;
  const vec2 footprint = fwidth(xz);  // before any discard (derivatives need the whole quad)
  const float elevation = abs(ray.y) / length(ray);
  if (!(t > 0.0) || elevation <= HAZE_END) discard;  // the ray misses the ground: background

  const float f = max(max(footprint.x, footprint.y), 1e-30);
  // The finest level with at least MIN_PIXELS pixels per cell, and the next two (every coarser
  // level's lines are lines of the third, which has full weight).
  const float finest = ceil(log2(MIN_PIXELS * f) / log2(10.0));
  float line = 0.0;
  for (int i = 0; i < 3; ++i) {
    const float spacing = exp2((finest + float(i)) * log2(10.0));
    const float weight = clamp(log2(spacing / (MIN_PIXELS * f)) / log2(FULL_PIXELS / MIN_PIXELS), 0.0, 1.0);
    line = max(line, weight * line_coverage(xz, footprint, spacing));
  }
  vec3 c = pc.ground.rgb * (1.0 - LINE_DARKNESS * line);
  c = mix(pc.background.rgb, c, smoothstep(HAZE_END, HAZE_START, elevation));
  out_color = vec4(linear_to_srgb(c), 1.0);
  // The projection's depth of view depth t (perspectiveRH_ZO): far / (far - near) * (1 - near / t).
  gl_FragDepth = clamp(pc.depth.x * (1.0 - pc.depth.y / t), 0.0, ONE_BELOW);
}
