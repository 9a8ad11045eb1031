#version 450
#extension GL_GOOGLE_include_directive : require
// Stage 3: skinning. One thread per vertex looping over the up to 16 instances of its chunk, so
// the vertex's attributes and influences are fetched once per instance from cache-warm texels and
// each output is one 16-byte store per attribute (shared/LAVAPIPE.md). Output is world space.
#include "common.glsl"
#include "quat.glsl"

layout(constant_id = 1) const uint DUAL_QUATERNION = 0;

vec4 skinmat(uint i) { return texelFetch(skinmat_in, int(i)); }

void main() {
  uint c = pc.group_base + gl_WorkGroupID.y;
  uint v = gl_GlobalInvocationID.x;
  uint vertex_count = chunks[c].vertex_count;
  if (v >= vertex_count) return;
  uint stride = chunks[c].vertex_stride;
  uint attributes = chunks[c].attributes;
  bool has_normal = (attributes & 1u) != 0u;
  bool has_tangent = (attributes & 2u) != 0u;
  uint groups = chunks[c].influence_groups;
  uint ibase = chunks[c].influence_base + v * groups;
  uint count = chunks[c].count;
  uint out_stride = chunks[c].out_stride;

  uint vb = chunks[c].vertex_base + v * stride;
  vec4 position = vec4(texelFetch(vertices, int(vb)).xyz, 1.0);
  vec3 normal = has_normal ? texelFetch(vertices, int(vb + 1u)).xyz : vec3(0.0);
  vec4 tangent = has_tangent ? texelFetch(vertices, int(vb + (has_normal ? 2u : 1u))) : vec4(0.0);

  for (uint k = 0u; k < count; ++k) {
    uint base = chunks[c].skinmat_r[k];
    vec3 p = vec3(0.0), n = vec3(0.0), t = vec3(0.0);
    if (DUAL_QUATERNION == 0u) {
      for (uint g = 0u; g < groups; ++g) {
        uvec4 joints = texelFetch(influence_joints, int(ibase + g));
        vec4 weights = texelFetch(influence_weights, int(ibase + g));
        for (int s = 0; s < 4; ++s) {
          float w = weights[s];
          if (w == 0.0) continue;
          uint m = base + joints[s] * SKINMAT_TEXELS;
          vec4 r0 = skinmat(m), r1 = skinmat(m + 1u), r2 = skinmat(m + 2u);
          p += w * vec3(dot(r0, position), dot(r1, position), dot(r2, position));
          if (has_normal) {
            vec3 n0 = skinmat(m + 3u).xyz, n1 = skinmat(m + 4u).xyz, n2 = skinmat(m + 5u).xyz;
            n += w * vec3(dot(n0, normal), dot(n1, normal), dot(n2, normal));
          }
          if (has_tangent) t += w * vec3(dot(r0.xyz, tangent.xyz), dot(r1.xyz, tangent.xyz), dot(r2.xyz, tangent.xyz));
        }
      }
    } else {
      vec4 real = vec4(0.0), dual = vec4(0.0), pivot = vec4(0.0);
      mat3 s3 = mat3(0.0);
      bool first = true;
      for (uint g = 0u; g < groups; ++g) {
        uvec4 joints = texelFetch(influence_joints, int(ibase + g));
        vec4 weights = texelFetch(influence_weights, int(ibase + g));
        for (int s = 0; s < 4; ++s) {
          float w = weights[s];
          if (w == 0.0) continue;
          uint m = base + joints[s] * SKINMAT_TEXELS;
          vec4 r = skinmat(m);
          if (first) {
            pivot = r;
            first = false;
          }
          // Blend in the pivot's hemisphere so that q and -q do not cancel.
          float ws = dot(pivot, r) < 0.0 ? -w : w;
          real += ws * r;
          dual += ws * skinmat(m + 1u);
          s3 += w * mat3(skinmat(m + 2u).xyz, skinmat(m + 3u).xyz, skinmat(m + 4u).xyz);
        }
      }
      float norm = length(real);
      real /= norm;
      dual /= norm;
      vec3 translation = 2.0 * quat_mul(dual, quat_conjugate(real)).xyz;
      mat3 rotation = mat3_cast(real);
      p = rotation * (s3 * position.xyz) + translation;
      if (has_normal) n = rotation * (transpose(inverse(s3)) * normal);
      if (has_tangent) t = rotation * (s3 * tangent.xyz);
    }
    uint o = chunks[c].vertex_w[k] + v * out_stride;
    vertices_out[o] = vec4(p, 1.0);
    if (has_normal) vertices_out[o + 1u] = vec4(normalize(n), 0.0);
    if (has_tangent) vertices_out[o + (has_normal ? 2u : 1u)] = vec4(normalize(t), tangent.w);
  }
}
