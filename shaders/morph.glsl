// SPDX-License-Identifier: MIT
// SPEC 14 morph targets inside skin.comp's one pass (docs/morph.md): the vertex is morphed per
// instance, then skinned as an unmorphed one. Mirrors cpu::morph_vertices (src/cpu/morph.hpp).
//
// Storage, sparse by vertex (CSR), in `vertices` after the mesh's vertices (VERTEX_TEXELS each):
//   vertex_count texels (first entry, entry count, 0, 0) as floats, one per vertex;
//   then the entries, VERTEX_TEXELS texels each: (dp.xyz, target), (dn.xyz, 0) with normals,
//   (dt.xyz, 0) with tangents; a vertex's entries are the targets that move it, ascending.
// Weights, transposed: one chunk-table texel holds one target's weights (float bits) of
// MORPH_RANK_GROUP consecutive ranks: rank r's of target t is component r % 4 of texel
// 2.z + (r / 4) * 2.w + t (chunk texel 2: z the chunk's first weight texel, w the target count).
// So a thread reads its vertex's entries only, never all targets; the upload bounds the entries
// per vertex (kMaxMorphEntries, records.hpp) so that the entry loop, run once per instance of the
// chunk, stays inside gallivm's iteration limit.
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
#define MORPH_RANK_GROUP 4
struct MorphEntries {
  uint entry, count;  // the vertex's first entry texel and its entry count
  vec4 dp[MORPH_CACHED];  // xyz delta, w target
  vec3 dn[MORPH_CACHED];
  vec3 dt[MORPH_CACHED];
  // Streamed weights (morph_vertex's `streamed`): now[e].x is the current rank's weight of entry
  // e, .yzw the next ranks' of its group; next[e] the following group's, fetched two entries per
  // rank.
  vec4 now[MORPH_CACHED];
  vec4 next[MORPH_CACHED];
};

// The texel of target `target`'s weights of the rank group holding rank `rank`.
uint morph_weight_texel(uint weights, uint targets, uint rank, float target) {
  return weights + (rank / uint(MORPH_RANK_GROUP)) * targets + uint(target);
}
vec4 morph_weight_group(uint texel) { return uintBitsToFloat(texelFetch(chunk_table, int(texel))); }
float morph_component(vec4 w, uint lane) { return lane == 0u ? w.x : lane == 1u ? w.y : lane == 2u ? w.z : w.w; }

// The vertex's cached entries, and with `streamed` its first rank group's weights.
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
    m.now[e] = streamed ? morph_weight_group(morph_weight_texel(weights, targets, 0u, m.dp[e].w)) : vec4(0.0);
    m.next[e] = vec4(0.0);
  }
  return m;
}

// False where the first dispatch leaves entries out (its rows go to the second).
bool morph_complete(MorphEntries m) { return m.count <= uint(MORPH_CACHED); }

// p' = p + sum_e w_e dp_e, n' = normalize(n + sum_e w_e dn_e), tangent xyz likewise, over the
// vertex's entries (the cached ones only unless `all_entries`), with rank `rank`'s weights from
// chunk-table texel `weights` on (morph_weight_texel). `streamed` (an unculled chunk's first
// dispatch, called for ranks 0, 1, ..., count - 1 in turn): the weights come from m.now, and
// each call fetches 2 texels of the next rank group, so a group of 4 ranks costs 8 weight
// gathers instead of 32; otherwise (culled ranks are not consecutive) one gather per entry.
void morph_vertex(inout MorphEntries m, uint weights, uint targets, uint rank, uint count, bool streamed, bool all_entries,
                  uint vertex_texels, bool has_normals, bool has_tangents,
                  inout vec4 position, inout vec3 normal, inout vec4 tangent) {
  uint lane = rank % uint(MORPH_RANK_GROUP);
  uint group = weights + (rank / uint(MORPH_RANK_GROUP)) * targets;
  vec3 dp = vec3(0.0), dn = vec3(0.0), dt = vec3(0.0);
  for (int e = 0; e < MORPH_CACHED; ++e) {
    float w = streamed ? m.now[e].x : morph_component(morph_weight_group(group + uint(m.dp[e].w)), lane);
    dp += w * m.dp[e].xyz;
    if (has_normals) dn += w * m.dn[e];
    if (has_tangents) dt += w * m.dt[e];
  }
  if (streamed) {
    // This call fetches entries 2 lane, 2 lane + 1 of the next group (the last one again past the
    // chunk's end) into the end of the shifting m.next, which holds the 8 in order after lane 3.
    uint last = (count - 1u) / uint(MORPH_RANK_GROUP);
    uint ahead = weights + min(rank / uint(MORPH_RANK_GROUP) + 1u, last) * targets;
    float t0 = lane == 0u ? m.dp[0].w : lane == 1u ? m.dp[2].w : lane == 2u ? m.dp[4].w : m.dp[6].w;
    float t1 = lane == 0u ? m.dp[1].w : lane == 1u ? m.dp[3].w : lane == 2u ? m.dp[5].w : m.dp[7].w;
    for (int e = 0; e < MORPH_CACHED - 2; ++e) m.next[e] = m.next[e + 2];
    m.next[MORPH_CACHED - 2] = morph_weight_group(ahead + uint(t0));
    m.next[MORPH_CACHED - 1] = morph_weight_group(ahead + uint(t1));
    bool turn = lane == uint(MORPH_RANK_GROUP) - 1u;
    for (int e = 0; e < MORPH_CACHED; ++e) m.now[e] = turn ? m.next[e] : m.now[e].yzwx;
  }
  if (all_entries) {
    for (uint e = uint(MORPH_CACHED); e < m.count; ++e) {
      uint at = m.entry + e * vertex_texels;
      vec4 d = texelFetch(vertices, int(at));
      float w = morph_component(morph_weight_group(group + uint(d.w)), lane);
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
