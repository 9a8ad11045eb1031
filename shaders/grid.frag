#version 450
#extension GL_GOOGLE_include_directive : require
#include "render.glsl"
// A procedural grid: anti-aliased lines one pixel wide (distance to the nearest line in units of
// its screen-space derivative), a major line every `cell.y` cells, faded into the background
// towards the edge of the square so that the plane has no visible border.
layout(push_constant) uniform GridPush {
  mat4 view_proj;
  vec4 center_extent;
  vec4 cell;
  vec4 ground;
  vec4 background;
} pc;

layout(location = 0) in vec2 ground_xz;
layout(location = 0) out vec4 out_color;

float line_coverage(vec2 coord) {
  const vec2 width = max(fwidth(coord), vec2(1e-6));
  const vec2 d = abs(fract(coord - 0.5) - 0.5) / width;
  return 1.0 - min(min(d.x, d.y), 1.0);
}

void main() {
  const vec2 coord = ground_xz / pc.cell.x;
  const float minor = line_coverage(coord);
  const float major = line_coverage(coord / pc.cell.y);
  vec3 c = pc.ground.rgb;
  c = mix(c, pc.ground.rgb * 0.78, minor);
  c = mix(c, pc.ground.rgb * 0.55, major);
  const float r = length(ground_xz - pc.center_extent.xy) / pc.center_extent.z;
  c = mix(c, pc.background.rgb, smoothstep(pc.cell.z, 1.0, r));
  out_color = vec4(linear_to_srgb(c), 1.0);
}
