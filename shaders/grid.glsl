// SPDX-License-Identifier: MIT
// The ground's push constants (grid.vert / grid.frag), mirrored by render::GridPush in
// src/render/renderer.cpp. Only the camera enters: the ground is fixed in the world (SPEC 11).
#ifndef VKSKIN_GRID_GLSL
#define VKSKIN_GRID_GLSL

layout(push_constant) uniform GridPush {
  vec4 eye;         // camera position (xyz)
  vec4 forward;     // unit view direction: the ray through the picture's centre
  vec4 ray_dx;      // change of the ray per unit of normalized device x (right)
  vec4 ray_dy;      // change of the ray per unit of normalized device y (down)
  vec4 depth;       // x = far / (far - near), y = near: the projection's depth of a view depth
  vec4 ground;      // ground colour (linear)
  vec4 background;  // background colour (linear), what the ground fades into at the horizon
} pc;

#endif
