// SPDX-License-Identifier: MIT
// 32-byte stores (shaderInt64, the kernels' PACKED_WORLD_STORES variants): on lavapipe every store
// instruction is a loop over the lanes, so two vec4 go out in one u64vec4 store
// (docs/performance-log.md).
#ifndef VKSKIN_PACKED_GLSL
#define VKSKIN_PACKED_GLSL
#extension GL_ARB_gpu_shader_int64 : require

uint64_t bits_of(float low, float high) { return packUint2x32(uvec2(floatBitsToUint(low), floatBitsToUint(high))); }
u64vec4 bits_of(vec4 a, vec4 b) { return u64vec4(bits_of(a.x, a.y), bits_of(a.z, a.w), bits_of(b.x, b.y), bits_of(b.z, b.w)); }

#endif
