// SPDX-License-Identifier: MIT
// Push constants shared by the snapshot shaders (render.vert/.frag, grid.vert/.frag); mirrored by
// render::DrawPush / GridPush in src/render/renderer.cpp.
#ifndef VKSKIN_RENDER_GLSL
#define VKSKIN_RENDER_GLSL

// One directional light plus ambient, applied to a base colour in linear space; the result is
// encoded to sRGB by hand (the target is UNORM so that the bytes do not depend on a format's
// conversion hardware).
const float AMBIENT = 0.35;
const float DIFFUSE = 0.65;

vec3 linear_to_srgb(vec3 c) {
  c = clamp(c, 0.0, 1.0);
  // sRGB transfer function (IEC 61966-2-1).
  return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), c));
}

#endif
