// SPDX-License-Identifier: MIT
#version 450
#extension GL_GOOGLE_include_directive : require
#include "grid.glsl"
// The ground: one triangle over the whole picture (no vertex buffer); each pixel intersects its
// own view ray with y = 0 in grid.frag. The ray is affine in device coordinates, so screen-linear
// interpolation of the corners' rays is exact, and it has length 1 along the view direction.
layout(location = 0) noperspective out vec3 ray;

void main() {
  // (-1, -1), (3, -1), (-1, 3): covers [-1, 1]^2.
  const vec2 ndc = vec2(float((gl_VertexIndex & 1) * 4 - 1), float((gl_VertexIndex & 2) * 2 - 1));
  ray = pc.forward.xyz + ndc.x * pc.ray_dx.xyz + ndc.y * pc.ray_dy.xyz;
  gl_Position = vec4(ndc, 0.5, 1.0);  // the depth comes from grid.frag
}
