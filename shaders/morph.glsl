// SPDX-License-Identifier: MIT
// SPEC 14 morph targets inside skin.comp's one pass (docs/morph.md): the vertex is morphed per
// instance, then skinned as an unmorphed one. Mirrors cpu::morph_vertices (src/cpu/morph.hpp).
//
// Storage, sparse by vertex (CSR), in `vertices` after the mesh's vertices (VERTEX_TEXELS each):
//   vertex_count texels (first entry, entry count, 0, 0) as floats, one per vertex;
//   then the entries, VERTEX_TEXELS texels each: (dp.xyz, target), (dn.xyz, 0) with normals,
//   (dt.xyz, 0) with tangents; a vertex's entries are the targets that move it, ascending.
// Weights, as windows: chunk-table texel 2.z + r * 2.w + t (chunk texel 2: z the first weight
// texel, w the target count) holds target t's weights (float bits) of rank r and the next 3 ranks
// of the cull segment. So a thread reads its vertex's entries only, never all targets; the
// upload bounds the entries per vertex (kMaxMorphEntries, records.hpp) so that the entry loop,
// run once per instance of the chunk, stays inside gallivm's iteration limit.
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
// registers: the loops over them unroll). Entries beyond them (rare: W6 averages 3.2 per vertex)
// are the second dispatch's: the first flags such a vertex's rows (morph_complete false) and
// computes them without those entries, the REDO dispatch adds them in a loop reading everything
// per instance. (A loop costs one pass on lavapipe even where no lane enters it.) Empty slots
// hold zero deltas of target 0.
#define MORPH_CACHED 8
#define MORPH_WINDOW 4
struct MorphEntries {
  uint entry, count;  // the vertex's first entry texel and its entry count
  vec4 dp[MORPH_CACHED];  // xyz delta, w target
  vec3 dn[MORPH_CACHED];
  vec3 dt[MORPH_CACHED];
  // Streamed weights (morph_vertex's `streamed`): entry e's weights of the next 3 ranks, from its
  // last window.
  vec3 ahead[MORPH_CACHED];
};

// Target `target`'s window of rank `rank`: its weights of ranks rank..rank+3.
vec4 morph_window(uint weights, uint targets, uint rank, float target) {
  return uintBitsToFloat(texelFetch(chunk_table, int(weights + rank * targets + uint(target))));
}

// The vertex's cached entries, and with `streamed` rank 0's windows of entries 2..7.
MorphEntries morph_load(uint vertex_base, uint vertex_count, uint vertex_texels, uint v, bool has_normals, bool has_tangents,
                        bool streamed, uint weights, uint targets) {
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
    // Entries 0 and 1 take their rank-0 window in morph_vertex's first call.
    m.ahead[e] = streamed && e >= 2 ? morph_window(weights, targets, 0u, m.dp[e].w).xyz : vec3(0.0);
  }
  return m;
}

// False where the first dispatch leaves entries out (its rows go to the second).
bool morph_complete(MorphEntries m) { return m.count <= uint(MORPH_CACHED); }

// p' = p + sum_e w_e dp_e, n' = normalize(n + sum_e w_e dn_e), tangent xyz likewise, over the
// vertex's entries (the cached ones only unless `all_entries`), with rank `rank`'s weights.
// `streamed` (an unculled chunk's first dispatch, called for ranks 0, 1, ..., in turn): each call
// reads the windows of 2 entries (2 (rank % 4) and the next), which last them 4 ranks, and takes
// the others' weights from m.ahead: 2 weight gathers per rank instead of 8. Otherwise (culled
// ranks are not consecutive) one gather per entry.
void morph_vertex(inout MorphEntries m, uint weights, uint targets, uint rank, bool streamed, bool all_entries,
                  uint vertex_texels, bool has_normals, bool has_tangents,
                  inout vec4 position, inout vec3 normal, inout vec4 tangent) {
  uint row = weights + rank * targets;  // rank's windows
  vec4 fresh0 = vec4(0.0), fresh1 = vec4(0.0);
  uint lane = rank % uint(MORPH_WINDOW);
  if (streamed) {
    float t0 = lane == 0u ? m.dp[0].w : lane == 1u ? m.dp[2].w : lane == 2u ? m.dp[4].w : m.dp[6].w;
    float t1 = lane == 0u ? m.dp[1].w : lane == 1u ? m.dp[3].w : lane == 2u ? m.dp[5].w : m.dp[7].w;
    fresh0 = uintBitsToFloat(texelFetch(chunk_table, int(row + uint(t0))));
    fresh1 = uintBitsToFloat(texelFetch(chunk_table, int(row + uint(t1))));
  }
  vec3 dp = vec3(0.0), dn = vec3(0.0), dt = vec3(0.0);
  for (int e = 0; e < MORPH_CACHED; ++e) {
    float w;
    if (streamed) {
      vec4 window = lane == uint(e / 2) ? ((e & 1) == 0 ? fresh0 : fresh1) : vec4(m.ahead[e], 0.0);
      w = window.x;
      m.ahead[e] = window.yzw;
    } else {
      w = uintBitsToFloat(texelFetch(chunk_table, int(row + uint(m.dp[e].w))).x);
    }
    dp += w * m.dp[e].xyz;
    if (has_normals) dn += w * m.dn[e];
    if (has_tangents) dt += w * m.dt[e];
  }
  if (all_entries) {
    for (uint e = uint(MORPH_CACHED); e < m.count; ++e) {
      uint at = m.entry + e * vertex_texels;
      vec4 d = texelFetch(vertices, int(at));
      float w = uintBitsToFloat(texelFetch(chunk_table, int(row + uint(d.w))).x);
      dp += w * d.xyz;
      if (has_normals) dn += w * texelFetch(vertices, int(at + 1u)).xyz;
      if (has_tangents) dt += w * texelFetch(vertices, int(at + (has_normals ? 2u : 1u))).xyz;
    }
  }
  position.xyz += dp;
  if (has_normals) normal = morph_normalized(normal + dn);
  if (has_tangents) tangent.xyz = morph_normalized(tangent.xyz + dt);
}

#endif
