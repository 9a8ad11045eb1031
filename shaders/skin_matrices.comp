#version 450
#extension GL_GOOGLE_include_directive : require
// Stage 2b: per instance and skin joint, J = world(skin joint) * inverse_bind, prepared for the
// skinning method: linear blend stores J's 3 rows (skin.comp derives the SPEC 3 normal matrix
// from them: arithmetic is cheaper than 3 more gathers there); dual quaternion stores the rigid
// part as a unit dual quaternion and the polar stretch (the CPU reference's two-phase scheme).
#include "common.glsl"
#include "quat.glsl"

layout(constant_id = 1) const uint DUAL_QUATERNION = 0;
const uint SKINMAT_TEXELS = DUAL_QUATERNION != 0u ? SKINMAT_TEXELS_DQ : SKINMAT_TEXELS_LB;

void main() {
  uint lane = gl_GlobalInvocationID.x;
  if (lane >= pc.instance_count) return;
  uint i = pc.first_instance + lane;
  uint skin_count = instances[i].skin_count;
  uint skin_base = instances[i].skin_base;
  uint wr = instances[i].world_r;
  uint out_base = instances[i].skinmat_w;
  for (uint k = 0u; k < skin_count; ++k) {
    uint joint = texelFetch(skin_joints, int(skin_base + k)).x;
    uint w = wr + joint * 4u;
    mat4 world = mat4(texelFetch(world_in, int(w)), texelFetch(world_in, int(w + 1u)), texelFetch(world_in, int(w + 2u)),
                      texelFetch(world_in, int(w + 3u)));
    uint b = (skin_base + k) * 4u;
    mat4 ib = mat4(texelFetch(inverse_binds, int(b)), texelFetch(inverse_binds, int(b + 1u)),
                   texelFetch(inverse_binds, int(b + 2u)), texelFetch(inverse_binds, int(b + 3u)));
    mat4 m = world * ib;
    uint o = out_base + k * SKINMAT_TEXELS;
    if (DUAL_QUATERNION == 0u) {
      mat4 mt = transpose(m);
      skinmat_out[o] = mt[0];
      skinmat_out[o + 1u] = mt[1];
      skinmat_out[o + 2u] = mt[2];
    } else {
      mat3 rotation, stretch;
      polar_decompose(mat3(m), rotation, stretch);
      vec4 real, dual;
      dual_quat_from_rigid(quat_from_rotation_matrix(rotation), m[3].xyz, real, dual);
      skinmat_out[o] = real;
      skinmat_out[o + 1u] = dual;
      skinmat_out[o + 2u] = vec4(stretch[0], 0.0);
      skinmat_out[o + 3u] = vec4(stretch[1], 0.0);
      skinmat_out[o + 4u] = vec4(stretch[2], 0.0);
    }
  }
}
