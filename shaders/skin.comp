// SPDX-License-Identifier: MIT
#version 450
#extension GL_GOOGLE_include_directive : require
// Stage 3: skinning. One thread per vertex looping over the up to 16 instances of its chunk: the
// vertex's attributes and influences are fetched once and reused for every instance; per
// instance the only per-lane reads are the influencing joints' skinning matrices (texel gathers,
// the cheap per-lane read on lavapipe, shared/LAVAPIPE.md). Output is world space.
//
// Each mesh layout is its own pipeline (specialization constants below): with the influence count
// and attributes known, the loops unroll and the branches vanish, which halved the time on
// lavapipe compared with run-time loop bounds (docs/performance.md).
//
// Two dispatches per run: the first computes only the regular formula and appends the vertex rows
// that need SPEC 3's fallback (no regular normal term, or regular terms that cancel; in dual
// quaternion skinning a singular influence or blended stretch) to a redo list; the second (REDO),
// indirect over that list, recomputes those rows with the full formula, which gives the first's
// result bit for bit wherever the first's applies. lavapipe executes both sides of every branch,
// so a fallback in the first dispatch would cost every vertex (docs/performance.md).
#include "common.glsl"
#include "quat.glsl"
#include "morph.glsl"

layout(constant_id = 1) const uint DUAL_QUATERNION = 0;
// Texels of 4 influence slots per vertex; 0 = read from the chunk table (meshes beyond 16 slots).
layout(constant_id = 2) const uint INFLUENCE_GROUPS = 1;
layout(constant_id = 3) const bool HAS_NORMALS = true;
layout(constant_id = 4) const bool HAS_TANGENTS = false;
// (5 is pose.comp's LAYERED.) A culled frame's first dispatch: its instances are a cull segment's
// visible entries, whose ranks it reads; unculled pipelines have no such read (it cost 6.5%).
layout(constant_id = 6) const bool CULLED = false;
// The second dispatch: one thread per redo-list entry (culled or not, from pc.segment).
layout(constant_id = 7) const bool REDO = false;
// Morph targets (morph.glsl): only chunks of a mesh with targets whose instances have a non-zero
// weight; meshes without targets and all-zero instances keep the pipelines without it.
layout(constant_id = 8) const bool MORPH = false;
const uint SKINMAT_TEXELS = DUAL_QUATERNION != 0u ? SKINMAT_TEXELS_DQ : SKINMAT_TEXELS_LB;
const uint VERTEX_TEXELS = 1u + (HAS_NORMALS ? 1u : 0u) + (HAS_TANGENTS ? 1u : 0u);
const uint MAX_GROUPS = INFLUENCE_GROUPS == 0u ? 64u : INFLUENCE_GROUPS;

vec4 skinmat(uint i) { return texelFetch(skinmat_in, int(i)); }
// A dual quaternion joint's symmetric stretch from its 2 texels (skin_matrices.comp): the
// diagonal in d.xyz, the elements above it in u.xyz.
mat3 stretch_from_texels(vec4 d, vec4 u) {
  return mat3(vec3(d.x, u.x, u.y), vec3(u.x, d.y, u.z), vec3(u.y, u.z, d.z));
}

// normalize(v), or `fallback` where v is zero (SPEC 3: the bind-pose normal); scaled first so that
// a large v (a nearly singular joint's 1/det) does not overflow the squared length. A NaN or Inf
// in v stays non-finite (never replaced by the fallback), so that the frame reports it.
vec3 normalize_or(vec3 v, vec3 fallback) {
  vec3 a = abs(v);
  float largest = max(max(a.x, a.y), a.z);
  if (largest == 0.0) return fallback;
  vec3 u = v * (1.0 / largest);
  return u * inversesqrt(dot(u, u));
}

float max_abs(vec3 v) {
  vec3 a = abs(v);
  return max(max(a.x, a.y), a.z);
}
float max_abs(mat3 m) { return max_abs(max(max(abs(m[0]), abs(m[1])), abs(m[2]))); }
mat3 cofactor(mat3 m) { return mat3(cross(m[1], m[2]), cross(m[2], m[0]), cross(m[0], m[1])); }

// The CPU reference's zero tests of a blended direction (cpu::finish_direction, reference.hpp) in
// float. The reference counts a sum of regular terms as zero at length <= 1e-12 * scale and the
// fallback cofactor(B) n (B t) at <= 1e-12 * |B|^2 |n| (|B| |t|); 1e-12 is ~4500 double ulps.
// Float sums carry rounding noise of a few float ulps (2^-23) of the sum of their terms'
// magnitudes, so here the threshold is FLOAT_ZERO = 1e-5 (~84 float ulps) of that: for normals
// sum_i |w_i N_i n| (each term's max-abs; the reference's sum w_i |N_i| |n| bounds it from above
// and costs 17 more operations per influence, +6% on W1), for tangents the reference's scale, and
// for the fallback the same |B| scales, max-abs norms throughout.
// Between the two thresholds a float result's direction is rounding noise anyway: there CPU and
// GPU may differ (docs/conventions.md, "Singular joints"). Comparisons are written so that NaN and Inf count
// as non-zero and reach the frame's non-finite report instead of a substituted bind direction.
const float FLOAT_ZERO = 1e-5;
bool counts_as_zero(vec3 v, float scale) { return max_abs(v) <= FLOAT_ZERO * scale; }
// fallback's zero test relative to |B|^power |d|, divided out one factor at a time (|B|^2 can
// overflow where the fallback itself is finite).
bool fallback_is_zero(vec3 f, float b_max, bool squared, vec3 bind) {
  if (b_max == 0.0) return true;
  float x = max_abs(f) / b_max;
  if (squared) x /= b_max;
  return x <= FLOAT_ZERO * max_abs(bind);
}
// The direction to normalize: the regular sum, else the fallback, else zero (normalize_or then
// takes the bind direction).
vec3 finish_direction(vec3 regular, float scale, vec3 fallback, float b_max, bool squared, vec3 bind) {
  if (!counts_as_zero(regular, scale)) return regular;
  return fallback_is_zero(fallback, b_max, squared, bind) ? vec3(0.0) : fallback;
}

// The first dispatch's test for a singular blended stretch s3 (symmetric): true wherever
// is_singular(s3, det) is, so that the second dispatch, which applies is_singular itself, sees
// every such vertex. Multiplies where is_singular divides three times (an overflow to Inf only
// flags more) and reads the 6 distinct elements; the 0.1% margin covers the rounding difference.
bool may_be_singular(mat3 s3, float det) {
  vec3 a = max(abs(vec3(s3[0][0], s3[1][1], s3[2][2])), abs(vec3(s3[0][1], s3[0][2], s3[1][2])));
  float scale = max(1.0, max(max(a.x, a.y), a.z));
  return abs(det) <= 1.001e-12 * (scale * scale * scale);
}

// Appends vertex v of row `row` to this dispatch's redo region; the appends that open a workgroup
// of the second dispatch count it in the region's VkDispatchIndirectCommand.
void append_redo(uint v, uint row) {
  uint e = atomicAdd(skin_flags[pc.flag_header + FLAG_COUNT], 1u);
  if (e % WORKGROUP_SIZE == 0u) atomicAdd(skin_flags[pc.flag_header], 1u);
  if (e == 0u) {
    skin_flags[pc.flag_header + 1u] = 1u;
    skin_flags[pc.flag_header + 2u] = 1u;
  }
  skin_flags[pc.flag_base + 2u * e] = v;
  skin_flags[pc.flag_base + 2u * e + 1u] = row;
}

void main() {
  // The vertex and the row of up to 16 instances this thread skins: its place in the first
  // dispatch's grid, or in the second an entry the first appended.
  if (pc.instance_count == 0u) return;  // a warm-up dispatch (Recorder::warm_up)
  uint v, row;
  if (REDO) {
    uint e = gl_GlobalInvocationID.x;
    uint entries = skin_flags[pc.flag_header + FLAG_COUNT];
    if (e == 0u) atomicAdd(status_redone, entries);
    if (e >= entries) return;
    v = skin_flags[pc.flag_base + 2u * e];
    row = skin_flags[pc.flag_base + 2u * e + 1u];
  } else {
    v = gl_GlobalInvocationID.x;
    row = gl_WorkGroupID.y;
  }
  // A culled frame's indirect dispatch (pc.segment): row y skins the visible ranks of the
  // segment's row y, whose first chunk (pc.group_base) has the mesh and rank 0's places.
  bool culled = REDO ? pc.segment != NO_SEGMENT : CULLED;
  uint c = (pc.group_base + (culled ? 0u : row)) * CHUNK_TEXELS;
  uvec4 mesh = texelFetch(chunk_table, int(c));
  uvec4 places = texelFetch(chunk_table, int(c + 1u));
  uint vertex_count = mesh.y;
  if (v >= vertex_count) return;
  uint groups = INFLUENCE_GROUPS == 0u ? mesh.w : INFLUENCE_GROUPS;
  uint ibase = mesh.z + v * groups;
  uvec4 extra = texelFetch(chunk_table, int(c + 2u));
  uint count = extra.x;
  // Culled: row y of the segment's rows (cull.comp): up to 16 visible ranks within 64 consecutive
  // ones as 2 masks from its first rank; the loop walks their bits. One read per thread: with a
  // rank per instance read from memory (a gather, or 16 ranks held in registers) the culled
  // pipeline cost 9% more per skinned vertex than the unculled one (docs/performance-log.md,
  // "Culled skin rows").
  uint rank_base = 0u, mask_lo = 0u, mask_hi = 0u;
  if (culled) {
    uvec4 r = texelFetch(cull_list, int(pc.cull_rows + extra.y + row));
    rank_base = r.x;
    mask_lo = r.y;
    mask_hi = r.z;
    count = r.w;
  }

  uint vb = mesh.x + v * VERTEX_TEXELS;
  vec4 bind_position = vec4(texelFetch(vertices, int(vb)).xyz, 1.0);
  vec3 bind_normal = HAS_NORMALS ? texelFetch(vertices, int(vb + 1u)).xyz : vec3(0.0);
  vec4 bind_tangent = HAS_TANGENTS ? texelFetch(vertices, int(vb + (HAS_NORMALS ? 2u : 1u))) : vec4(0.0);
  // MORPH: the vertex's targets, read once for the chunk's instances; an unculled first dispatch
  // streams the weights of its consecutive ranks (morph.glsl).
  MorphEntries morph_entries;
  bool morph_streamed = !REDO && !culled;
  if (MORPH) morph_entries = morph_load(mesh.x, vertex_count, VERTEX_TEXELS, v, HAS_NORMALS, HAS_TANGENTS, morph_streamed, extra.z, extra.w);
  // Loaded once for all instances (a dynamic group count reloads them per instance).
  uvec4 joints0 = texelFetch(influence_joints, int(ibase));
  vec4 weights0 = texelFetch(influence_weights, int(ibase));

  // Exponent bits of everything written, tested once per thread after the loop: a report inside
  // it would be a per-lane atomic loop per instance on lavapipe.
  uvec4 exponents = uvec4(0u);
  bool flagged = false;  // first dispatch: an instance of the row needs the second
  for (uint k = 0u; k < count; ++k) {
    // The chunk's instances lie at a constant stride in skinmat and in the output (placed so).
    // Culled: the k-th visible entry's rank in its segment, which places it as k places an instance.
    uint rank = k;
    if (culled) {
      bool low = mask_lo != 0u;
      uint bit = uint(findLSB(low ? mask_lo : mask_hi));
      rank = rank_base + (low ? bit : 32u + bit);
      mask_lo = low ? mask_lo & (mask_lo - 1u) : mask_lo;
      mask_hi = low ? mask_hi : mask_hi & (mask_hi - 1u);
    }
    uint base = places.x + rank * places.y;
    vec4 position = bind_position;
    vec3 normal = bind_normal;
    vec4 tangent = bind_tangent;
    if (MORPH) {
      morph_vertex(morph_entries, extra.z, extra.w, rank, morph_streamed, REDO, VERTEX_TEXELS, HAS_NORMALS, HAS_TANGENTS,
                   position, normal, tangent);
      flagged = flagged || (!REDO && !morph_complete(morph_entries));  // entries beyond the cached: the second's
    }
    vec3 p = vec3(0.0), n = vec3(0.0), t = vec3(0.0);
    vec4 real = vec4(0.0), dual = vec4(0.0), pivot = vec4(0.0);
    vec4 b0 = vec4(0.0), b1 = vec4(0.0), b2 = vec4(0.0);
    mat3 s3 = mat3(0.0);
    bool have_pivot = false;
    // SPEC 3 as the CPU reference: singular joints add nothing to normals or tangents; a vertex
    // whose regular terms are absent or cancel falls back to the cofactor of its blended matrix
    // (B t for tangents), then to the bind direction.
    float singular_weight = 0.0;  // dual quaternion: sum of w over singular influences
    float n_scale = 0.0, t_scale = 0.0;
    for (uint g = 0u; g < MAX_GROUPS; ++g) {
      if (g >= groups) break;
      uvec4 joints = g == 0u ? joints0 : texelFetch(influence_joints, int(ibase + g));
      vec4 weights = g == 0u ? weights0 : texelFetch(influence_weights, int(ibase + g));
      for (int s = 0; s < 4; ++s) {
        // Empty slots have weight 0 and joint 0: they add 0 * (finite J) to positions, and
        // skipping them would branch. Normal terms divide by det(J3), so there the weight-0 and
        // singular slots are selected away, never multiplied (0 * Inf = NaN). A non-finite J
        // cannot reach here unnoticed: skin_matrices.comp flags the frame.
        float w = weights[s];
        uint m = base + joints[s] * SKINMAT_TEXELS;
        if (DUAL_QUATERNION == 0u) {
          vec4 r0 = skinmat(m), r1 = skinmat(m + 1u), r2 = skinmat(m + 2u);
          b0 += w * r0;
          b1 += w * r1;
          b2 += w * r2;
          // skin_matrices.comp marks singular joints in the lowest mantissa bit of J3[0][0]
          // (-0 where that element is zero): one test per influence instead of SPEC 3's.
          uint mark = floatBitsToUint(r0.x);
          bool regular = w != 0.0 && (mark & 1u) == 0u && mark != 0x80000000u;
          if (HAS_NORMALS) {
            // SPEC 3 normal matrix inverse(J3)^T = cofactor(J3) / det(J3), from the rows of J3.
            vec3 c0 = cross(r1.xyz, r2.xyz), c1 = cross(r2.xyz, r0.xyz), c2 = cross(r0.xyz, r1.xyz);
            float det = dot(r0.xyz, c0);
            float f = regular ? w / det : 0.0;
            vec3 term = f * vec3(dot(c0, normal), dot(c1, normal), dot(c2, normal));
            n += term;
            n_scale += max_abs(term);
          }
          if (HAS_TANGENTS) {
            float wt = regular ? w : 0.0;
            t += wt * vec3(dot(r0.xyz, tangent.xyz), dot(r1.xyz, tangent.xyz), dot(r2.xyz, tangent.xyz));
            t_scale += wt * max_abs(max(max(abs(r0.xyz), abs(r1.xyz)), abs(r2.xyz)));
          }
        } else {
          vec4 r = skinmat(m);
          // Blend in the pivot's hemisphere so that q and -q do not cancel (ties: quat.glsl). The
          // pivot is the first influence with weight (as the CPU reference); the sign is +1 up to
          // and including it (dot(q, q) >= 0, dot(0, q) = 0), so only later influences are tested
          // and, until one has weight, `pivot` follows r unused: no test in the first slot and
          // no take flag (1.5-2% of the first dispatch, docs/performance-log.md).
          float ws = have_pivot && hemisphere_flips(pivot, r) ? -w : w;
          pivot = have_pivot ? pivot : r;
          have_pivot = have_pivot || w != 0.0;
          real += ws * r;
          dual += ws * skinmat(m + 1u);
          vec4 st0 = skinmat(m + 2u);
          mat3 stretch = stretch_from_texels(st0, skinmat(m + 3u));
          s3 += w * stretch;
          // skin_matrices.comp marks singular joints with 1 in the first stretch texel's w (0
          // otherwise). Weights are finite and >= 0 (validate_mesh), so the sum of w times the
          // mark cannot cancel: non-zero exactly where a weighted influence is singular, for one
          // FMA per influence instead of two tests.
          if (HAS_NORMALS || HAS_TANGENTS) singular_weight += w * st0.w;
        }
      }
    }
    // This instance needs SPEC 3's fallback, which only the second dispatch computes.
    bool redo = false;
    if (DUAL_QUATERNION == 0u) {
      p = vec3(dot(b0, position), dot(b1, position), dot(b2, position));
      bool normal_zero = HAS_NORMALS && counts_as_zero(n, n_scale);
      bool tangent_zero = HAS_TANGENTS && counts_as_zero(t, t_scale * max_abs(tangent.xyz));
      redo = normal_zero || tangent_zero;
      if (REDO) {
        mat3 b = transpose(mat3(b0.xyz, b1.xyz, b2.xyz));  // sum_i w_i J3_i (rows b0..b2)
        float b_max = max_abs(b);
        if (HAS_NORMALS) {
          vec3 f = normal_zero ? cofactor(b) * normal : vec3(0.0);
          n = finish_direction(n, n_scale, f, b_max, true, normal);
        }
        if (HAS_TANGENTS) t = finish_direction(t, t_scale * max_abs(tangent.xyz), b * tangent.xyz, b_max, false, tangent.xyz);
      }
    }
    if (DUAL_QUATERNION != 0u) {
      // One division instead of 8 (each a separate divide on lavapipe); within an ulp of real / norm.
      float inv_norm = 1.0 / length(real);
      real *= inv_norm;
      dual *= inv_norm;
      vec3 translation = 2.0 * quat_mul(dual, quat_conjugate(real)).xyz;
      mat3 rotation = mat3_cast(real);
      p = rotation * (s3 * position.xyz) + translation;
      if (HAS_NORMALS || HAS_TANGENTS) {
        // As cpu::skin_dual_quaternion: M_n = R_n S_n, the blend of the regular influences; with
        // none singular that is the blend above, M_n = R S, whose normal inverse(M_n)^T n points
        // along R cofactor(S) n * sign(det S) (finite where S is large) and tangent R S t.
        // s3 is symmetric, so is its cofactor: 6 distinct elements, and det(s3) from the first column.
        vec3 c0 = cross(s3[1], s3[2]);
        float c11 = s3[2].z * s3[0].x - s3[2].x * s3[0].z;
        float c12 = s3[2].x * s3[0].y - s3[2].y * s3[0].x;
        float c22 = s3[0].x * s3[1].y - s3[0].y * s3[1].x;
        vec3 cof_n = vec3(dot(c0, normal), dot(vec3(c0.y, c11, c12), normal), dot(vec3(c0.z, c12, c22), normal));
        float det_s = dot(s3[0], c0);
        n = rotation * cof_n * (det_s < 0.0 ? -1.0 : 1.0);
        t = rotation * (s3 * tangent.xyz);
        // Rare, the second dispatch's: a singular influence (R_n, S_n of the regular ones, pivot
        // the first of them), or a singular M_n. Where no influence is regular or M_n is
        // singular, the linear blend's fallback cofactor(B) n (B t), B = sum_i w_i J3_i with
        // J3_i = R_i S_i, then the bind direction. (lavapipe runs this block for every lane,
        // taken or not, even behind a subgroupAny test: in the first dispatch it doubled the
        // dual quaternion skin stage. See README.)
        bool rare = singular_weight != 0.0 || (REDO ? is_singular(s3, det_s) : may_be_singular(s3, det_s));
        redo = rare;
        if (REDO) {
          uint rare_groups = rare ? groups : 0u;
          vec4 real_regular = vec4(0.0), pivot_regular = vec4(0.0);
          mat3 s3_regular = mat3(0.0), b = mat3(0.0);
          bool have_regular_pivot = false;
          for (uint g = 0u; g < rare_groups; ++g) {
            uvec4 joints = texelFetch(influence_joints, int(ibase + g));
            vec4 weights = texelFetch(influence_weights, int(ibase + g));
            for (int s = 0; s < 4; ++s) {
              float w = weights[s];
              uint m = base + joints[s] * SKINMAT_TEXELS;
              vec4 r = skinmat(m), st0 = skinmat(m + 2u);
              mat3 stretch = stretch_from_texels(st0, skinmat(m + 3u));
              b += w * (mat3_cast(r) * stretch);
              bool regular = w != 0.0 && st0.w == 0.0;
              bool take = regular && !have_regular_pivot;
              pivot_regular = take ? r : pivot_regular;
              have_regular_pivot = have_regular_pivot || take;
              float wr = regular ? w : 0.0;
              real_regular += hemisphere_sign(pivot_regular, r) * wr * r;
              s3_regular += wr * stretch;
            }
          }
          if (rare_groups != 0u) {
            mat3 m_n = have_regular_pivot ? mat3_cast(real_regular / length(real_regular)) * s3_regular : mat3(0.0);
            float det_n = determinant(m_n);
            bool use_mn = have_regular_pivot && !is_singular(m_n, det_n);
            float b_max = max_abs(b);
            vec3 fn = cofactor(b) * normal, ft = b * tangent.xyz;
            n = use_mn ? cofactor(m_n) * normal * (det_n < 0.0 ? -1.0 : 1.0)
                       : (fallback_is_zero(fn, b_max, true, normal) ? vec3(0.0) : fn);
            t = use_mn ? m_n * tangent.xyz : (fallback_is_zero(ft, b_max, false, tangent.xyz) ? vec3(0.0) : ft);
          }
        }
      }
    }
    uint o = places.z + rank * places.w + v * VERTEX_TEXELS;
    vec4 out_p = vec4(p, 1.0);
    vertices_out[o] = out_p;
    uvec4 e = exponent_bits(out_p);
    if (HAS_NORMALS) {
      vec4 out_n = vec4(normalize_or(n, normal), 0.0);
      vertices_out[o + 1u] = out_n;
      e = max(e, exponent_bits(out_n));
    }
    if (HAS_TANGENTS) {
      vec4 out_t = vec4(normalize_or(t, tangent.xyz), tangent.w);
      vertices_out[o + (HAS_NORMALS ? 2u : 1u)] = out_t;
      e = max(e, exponent_bits(out_t));
    }
    // A row the second dispatch redoes reports its own outputs there.
    bool provisional = !REDO && redo;
    exponents = max(exponents, provisional ? uvec4(0u) : e);
    flagged = flagged || provisional;
  }
  if (!REDO && (flagged || (pc.redo_all != 0u && count != 0u))) append_redo(v, row);
  if (has_non_finite(exponents)) report_non_finite(STATUS_VERTEX, 0xffffffffu);
}
