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

// A vertex's first MORPH_CACHED entries are read once for all the instances of its chunk (held in
// registers: the loops over them unroll), so that an instance costs one weight gather per cached
// entry; entries beyond them (rare: W6 averages 3.2 per vertex) take a loop reading everything
// per instance. Empty slots hold zero deltas of target 0.
#define MORPH_CACHED 8
struct MorphEntries {
  uint entry, count;  // the vertex's first entry texel and its entry count
  vec4 dp[MORPH_CACHED];  // xyz delta, w target
  vec3 dn[MORPH_CACHED];
  vec3 dt[MORPH_CACHED];
};

MorphEntries morph_load(uint vertex_base, uint vertex_count, uint vertex_texels, uint v, bool has_normals, bool has_tangents) {
  MorphEntries m;
  uint header = morph_header(vertex_base, vertex_count, vertex_texels, v);
  vec4 range = texelFetch(vertices, int(header));
  m.entry = morph_header(vertex_base, vertex_count, vertex_texels, vertex_count) + uint(range.x) * vertex_texels;
  m.count = uint(range.y);
  for (int e = 0; e < MORPH_CACHED; ++e) {
    bool have = uint(e) < m.count;
    // An empty slot reads the vertex's own header (always in range) and keeps zeros.
    uint at = have ? m.entry + uint(e) * vertex_texels : header;
    m.dp[e] = have ? texelFetch(vertices, int(at)) : vec4(0.0);
    m.dn[e] = has_normals && have ? texelFetch(vertices, int(at + 1u)).xyz : vec3(0.0);
    m.dt[e] = has_tangents && have ? texelFetch(vertices, int(at + (has_normals ? 2u : 1u))).xyz : vec3(0.0);
  }
  return m;
}

float morph_weight(uint weights, float target) { return uintBitsToFloat(texelFetch(chunk_table, int(weights + uint(target))).x); }

// p' = p + sum_e w_e dp_e, n' = normalize(n + sum_e w_e dn_e), tangent xyz likewise, over the
// vertex's entries; weights from chunk-table texel `weights` on, indexed by target.
void morph_vertex(MorphEntries m, uint weights, uint vertex_texels, bool has_normals, bool has_tangents,
                  inout vec4 position, inout vec3 normal, inout vec4 tangent) {
  vec3 dp = vec3(0.0), dn = vec3(0.0), dt = vec3(0.0);
  for (int e = 0; e < MORPH_CACHED; ++e) {
    float w = morph_weight(weights, m.dp[e].w);
    dp += w * m.dp[e].xyz;
    if (has_normals) dn += w * m.dn[e];
    if (has_tangents) dt += w * m.dt[e];
  }
  for (uint e = uint(MORPH_CACHED); e < m.count; ++e) {
    uint at = m.entry + e * vertex_texels;
    vec4 d = texelFetch(vertices, int(at));
    float w = morph_weight(weights, d.w);
    dp += w * d.xyz;
    if (has_normals) dn += w * texelFetch(vertices, int(at + 1u)).xyz;
    if (has_tangents) dt += w * texelFetch(vertices, int(at + (has_normals ? 2u : 1u))).xyz;
  }
  position.xyz += dp;
  if (has_normals) normal = morph_normalized(normal + dn);
  if (has_tangents) tangent.xyz = morph_normalized(tangent.xyz + dt);
}

#endif
