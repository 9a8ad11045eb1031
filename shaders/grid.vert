#version 450
// The ground: one square on the y = 0 plane, four vertices made from gl_VertexIndex (a triangle
// strip; no vertex buffer).
layout(push_constant) uniform GridPush {
  mat4 view_proj;
  vec4 center_extent;  // x, z of the centre; half side; unused
  vec4 cell;           // minor cell size; major every `y` cells; fade start (fraction of the half side); unused
  vec4 ground;         // ground colour (linear)
  vec4 background;     // background colour (linear), what the grid fades into
} pc;

layout(location = 0) out vec2 ground_xz;

void main() {
  const vec2 corner = vec2(float(gl_VertexIndex & 1), float((gl_VertexIndex >> 1) & 1)) * 2.0 - 1.0;
  ground_xz = pc.center_extent.xy + corner * pc.center_extent.z;
  gl_Position = pc.view_proj * vec4(ground_xz.x, 0.0, ground_xz.y, 1.0);
}
