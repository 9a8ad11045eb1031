// SPDX-License-Identifier: MIT
// SPEC 14 morph targets inside skin.comp's one pass (docs/morph.md): the vertex is morphed per
// instance, then skinned as an unmorphed one. Mirrors cpu::morph_vertices (src/cpu/morph.hpp).
//
// Storage, sparse by vertex (CSR), in `vertices` after the mesh's vertices (VERTEX_TEXELS each):
//   vertex_count texels (first entry, entry count, 0, 0) as floats, one per vertex;
//   then the entries, VERTEX_TEXELS texels each: (dp.xyz, target), (dn.xyz, 0) with normals,
//   (dt.xyz, 0) with tangents; a vertex's entries are the targets that move it, ascending.
// Weights: per instance, one chunk-table texel per target (x = the float's bits), rank r's from
// chunk texel 2.z + r * 2.w. So a thread loops over its vertex's entries only, never over all
// targets; the upload bounds the entries per vertex (kMaxMorphEntries, records.hpp) so that the
// loop, run once per instance of the chunk, stays inside gallivm's iteration limit.
#ifndef VKSKIN_MORPH_GLSL
#define VKSKIN_MORPH_GLSL

// The texel of vertex v's (first, count) header; entries follow the headers.
uint morph_header(uint vertex_base, uint vertex_count, uint vertex_texels, uint v) {
  return vertex_base + vertex_count * vertex_texels + v;
}

// normalize(v), zero staying zero (cpu::morph_vertices's normalized_or_zero).
vec3 morph_normalized(vec3 v) {
  float len2 = dot(v, v);
  return len2 > 0.0 ? v * inversesqrt(len2) : vec3(0.0);
}

// p' = p + sum_e w_e dp_e, n' = normalize(n + sum_e w_e dn_e), tangent xyz likewise, over the
// `count` entries from texel `entry` (VERTEX_TEXELS apart); weights from chunk-table texel
// `weights` on, indexed by target.
void morph_vertex(uint entry, uint count, uint weights, uint vertex_texels, bool has_normals, bool has_tangents,
                  inout vec4 position, inout vec3 normal, inout vec4 tangent) {
  vec3 dp = vec3(0.0), dn = vec3(0.0), dt = vec3(0.0);
  for (uint e = 0u; e < count; ++e) {
    uint at = entry + e * vertex_texels;
    vec4 d = texelFetch(vertices, int(at));
    float w = uintBitsToFloat(texelFetch(chunk_table, int(weights + uint(d.w))).x);
    dp += w * d.xyz;
    if (has_normals) dn += w * texelFetch(vertices, int(at + 1u)).xyz;
    if (has_tangents) dt += w * texelFetch(vertices, int(at + (has_normals ? 2u : 1u))).xyz;
  }
  position.xyz += dp;
  if (has_normals) normal = morph_normalized(normal + dn);
  if (has_tangents) tangent.xyz = morph_normalized(tangent.xyz + dt);
}

#endif
