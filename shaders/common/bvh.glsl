// The ground truth's scene: its BVH (src/trace/bvh.rs builds and mirrors
// it), the triangles in BVH order, their shading data and materials, and
// the base-colour texels (sampled by hand at level 0, with the material's
// wrap modes and magnification filter) and the vertex colours.
// Set BVH_SET, bindings BVH_BINDING .. BVH_BINDING + 5 of every pass that
// traces: set 1, bindings 2-7 unless the including shader defines them
// (the VPL estimators' shadow rays bind them at set 2, visibility.glsl).
#ifndef BVH_GLSL
#define BVH_GLSL
#ifndef BVH_SET
#define BVH_SET 1
#define BVH_BINDING 2
#endif

// The nodes and the triangles' vertices, the data every step of a
// traversal reads, are uniform texel buffers rather than storage buffers:
// lavapipe loads a storage buffer at addresses that differ across a SIMD
// row one lane and one component at a time, each behind a branch, while a
// texel fetch gathers a whole texel per lane (the quick Cornell box's
// ground truth: 0.78 Mrays/s from storage buffers, 0.97 with the vertices
// fetched, 2.1 with the nodes too; a GPU reads either through its caches).
// Per node (src/trace/bvh.rs's BvhNode), two RGBA32UI texels (bits,
// exactly: a float fetch may flush small integers' denormal bit patterns):
// (min corner as float bits, count), (max corner as float bits, first).
// Inner node (count 0): children at first and first + 1; leaf: triangle
// slots first .. first + count - 1. A scene without triangles has one leaf
// holding one degenerate (all-zero) triangle, which no ray hits.
layout(set = BVH_SET, binding = BVH_BINDING + 0) uniform usamplerBuffer bvh_node_texels;
// Per triangle slot, three texels: its vertices; the first one's w is 1
// where the triangle's material is alpha-masked (its alpha is tested at
// every hit); the second one's w the density per m² at which the trace's
// emitter sampling chooses a point of it (0: it emits nothing).
layout(set = BVH_SET, binding = BVH_BINDING + 1) uniform samplerBuffer tri_position_texels;

// Vertex k of slot s is tri_position(3s + k).
vec4 tri_position(uint i) {
    return texelFetch(tri_position_texels, int(i));
}
// Per triangle slot: normals with u (xyz, w) at its three vertices, then
// (v0, v1, v2, material index as bits).
layout(set = BVH_SET, binding = BVH_BINDING + 2, std430) readonly buffer TriShading { vec4 tri_shading[]; };
struct TraceMaterial {
    vec4 base_color_factor;
    // First texel in `texels`, size; width 0: no texture.
    uint texel_offset;
    uint width;
    uint height;
    // Bits 0-1: wrap s, bits 2-3: wrap t (TRACE_WRAP_*); bit 4: nearest
    // magnification (a hit has no footprint: level 0, magnified).
    uint sampler_bits;
    // Alpha below it is not surface (glTF MASK; -1: opaque).
    float alpha_cutoff;
    // The emissive texture's first texel and size (width 0: none).
    uint emissive_texel_offset;
    uint emissive_width;
    uint emissive_height;
    // Emitted radiance, W/(m²·sr), × the emissive texture; the sides that
    // emit: 0 none, 1 the front (counter-clockwise winding), 2 both.
    vec3 emissive;
    uint emissive_sides;
};
#define TRACE_WRAP_REPEAT 0u
#define TRACE_WRAP_MIRROR 1u
#define TRACE_WRAP_CLAMP 2u
#define TRACE_NEAREST 16u
layout(set = BVH_SET, binding = BVH_BINDING + 3, std430) readonly buffer Materials { TraceMaterial trace_materials[]; };
// RGBA8, sRGB-encoded colour, red in the low byte.
layout(set = BVH_SET, binding = BVH_BINDING + 4, std430) readonly buffer Texels { uint texels[]; };
// Per triangle slot: COLOR_0 at its three vertices, RGBA16 unorm as
// (packUnorm2x16(r, g), packUnorm2x16(b, a)); a single element, unread,
// where the scene has none (TRACE_VERTEX_COLORS false).
layout(set = BVH_SET, binding = BVH_BINDING + 5, std430) readonly buffer TriColors { uvec2 tri_colors[]; };

// Specialization constants (src/trace/mod.rs TraceScene::specialization):
// whether a material is alpha-masked, whether the scene has vertex colours.
// False, their code folds away: the mask test sits in the traversal's
// innermost loop.
layout(constant_id = 0) const bool TRACE_ALPHA_MASKS = false;
layout(constant_id = 1) const bool TRACE_VERTEX_COLORS = false;

// Most levels the stack holds (src/trace/bvh.rs's MAX_DEPTH refuses deeper builds).
#define BVH_STACK 64

struct BvhHit {
    float t;
    uint slot;
    float u;
    float v;
};

float srgb_to_linear(float c) {
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

// t mod p for an integer-valued t, in [0, p): from a float quotient, one
// step corrects its rounding. Integer `%` is what lavapipe runs one SIMD
// lane at a time (shaders/common/udiv.glsl), and the mask test runs this
// at every candidate hit: with it a tree's ground truth took 2.2× as long.
float trace_mod(float t, float p) {
    float r = t - p * floor(t / p);
    if (r < 0.0) r += p;
    if (r >= p) r -= p;
    return r;
}

// Texel index t (integer-valued) of a row or column of n under a wrap mode
// (as Vulkan's repeat, mirrored repeat and clamp to edge). Far outside the
// texture, where floats step by more than a texel, the last line still
// keeps every read inside it (a NaN included).
uint trace_wrap(float t, float n, uint mode) {
    float r = t;
    if (mode == TRACE_WRAP_MIRROR) {
        r = trace_mod(t, 2.0 * n);
        r = r < n ? r : 2.0 * n - 1.0 - r;
    } else if (mode != TRACE_WRAP_CLAMP) {
        r = trace_mod(t, n);
    }
    return r >= 0.0 ? uint(min(r, n - 1.0)) : 0u;
}

// Texel t (integer-valued) of m's texture, wrapped; its colour decoded from
// sRGB unless `alpha_only` (the mask test reads alpha, which is linear;
// every call passes a constant, so the decode folds away there).
vec4 trace_texel(TraceMaterial m, vec2 t, bool alpha_only) {
    uint x = trace_wrap(t.x, float(m.width), m.sampler_bits & 3u);
    uint y = trace_wrap(t.y, float(m.height), (m.sampler_bits >> 2) & 3u);
    uint rgba = texels[m.texel_offset + y * m.width + x];
    vec4 c = vec4(rgba & 0xffu, (rgba >> 8) & 0xffu, (rgba >> 16) & 0xffu, rgba >> 24) / 255.0;
    if (alpha_only) return c;
    return vec4(srgb_to_linear(c.r), srgb_to_linear(c.g), srgb_to_linear(c.b), c.a);
}

// m's texture at uv, level 0 (the rasterised passes filter the mip chain; a
// ray hit has no footprint), bilinear unless the sampler magnifies with
// nearest. Only its alpha is meaningful when `alpha_only`.
vec4 trace_texture(TraceMaterial m, vec2 uv, bool alpha_only) {
    // A finite uv of 1e38 times the size is infinite, and inf − floor(inf)
    // a NaN filter weight: bounded, the weights stay finite.
    vec2 st = clamp(uv * vec2(m.width, m.height), vec2(-1e30), vec2(1e30));
    if ((m.sampler_bits & TRACE_NEAREST) != 0u) return trace_texel(m, floor(st), alpha_only);
    st -= 0.5;
    vec2 i = floor(st);
    vec2 f = st - i;
    vec4 a = mix(trace_texel(m, i, alpha_only), trace_texel(m, i + vec2(1, 0), alpha_only), f.x);
    vec4 b = mix(trace_texel(m, i + vec2(0, 1), alpha_only), trace_texel(m, i + vec2(1, 1), alpha_only), f.x);
    return mix(a, b, f.y);
}

// The texture coordinates at barycentrics (u, v) of a triangle slot.
vec2 trace_uv(uint slot, float u, float v) {
    vec4 extra = tri_shading[4u * slot + 3u];
    float w = 1.0 - u - v;
    return w * vec2(tri_shading[4u * slot].w, extra.x) + u * vec2(tri_shading[4u * slot + 1u].w, extra.y)
        + v * vec2(tri_shading[4u * slot + 2u].w, extra.z);
}

// COLOR_0 at barycentrics (u, v) of a triangle slot (white where the scene
// has none: then tri_colors holds one placeholder element).
vec4 trace_vertex_color(uint slot, float u, float v) {
    if (!TRACE_VERTEX_COLORS) return vec4(1.0);
    vec4 c[3];
    for (uint k = 0u; k < 3u; ++k) {
        uvec2 p = tri_colors[3u * slot + k];
        c[k] = vec4(unpackUnorm2x16(p.x), unpackUnorm2x16(p.y));
    }
    return (1.0 - u - v) * c[0] + u * c[1] + v * c[2];
}

// The base colour at a hit: factor × texture × vertex colour.
vec4 trace_base_color(uint slot, float u, float v) {
    TraceMaterial m = trace_materials[floatBitsToUint(tri_shading[4u * slot + 3u].w)];
    vec4 c = m.base_color_factor * trace_vertex_color(slot, u, v);
    if (m.width > 0u) c *= trace_texture(m, trace_uv(slot, u, v), false);
    return c;
}

// Whether a ray meeting a slot at (u, v) meets surface: always, unless the
// triangle's material is alpha-masked and the base colour's alpha there is
// below its cutoff (as the G-buffer, RSM and shadow map cut it, reading the
// texture at level 0 too).
bool trace_is_surface(uint slot, float u, float v) {
    if (!TRACE_ALPHA_MASKS || tri_position(3u * slot).w == 0.0) return true;
    TraceMaterial m = trace_materials[floatBitsToUint(tri_shading[4u * slot + 3u].w)];
    float alpha = m.base_color_factor.a * trace_vertex_color(slot, u, v).a;
    if (m.width > 0u) alpha *= trace_texture(m, trace_uv(slot, u, v), true).a;
    return alpha >= m.alpha_cutoff;
}

// The radiance slot emits at barycentrics (u, v) towards the unit
// direction `out_dir` (from the surface): 0 from a side that does not emit.
vec3 trace_emission(uint slot, float u, float v, vec3 out_dir) {
    TraceMaterial m = trace_materials[floatBitsToUint(tri_shading[4u * slot + 3u].w)];
    if (m.emissive_sides == 0u) return vec3(0.0);
    if (m.emissive_sides == 1u) {
        vec3 v0 = tri_position(3u * slot).xyz;
        vec3 front = cross(tri_position(3u * slot + 1u).xyz - v0, tri_position(3u * slot + 2u).xyz - v0);
        if (dot(front, out_dir) <= 0.0) return vec3(0.0);
    }
    vec3 radiance = m.emissive;
    if (m.emissive_width > 0u) {
        TraceMaterial e = m;
        e.texel_offset = m.emissive_texel_offset;
        e.width = m.emissive_width;
        e.height = m.emissive_height;
        radiance *= trace_texture(e, trace_uv(slot, u, v), false).rgb;
    }
    return radiance;
}

// The density per m² at which the trace's emitter sampling chooses a point
// of slot (0 where it emits nothing).
float trace_emission_pdf(uint slot) {
    return tri_position(3u * slot + 1u).w;
}

// The albedo at a hit, clamped to [0, 1] as the rasterised passes do.
vec3 trace_albedo(uint slot, float u, float v) {
    return clamp(trace_base_color(slot, u, v).rgb, 0.0, 1.0);
}

// The direction with zero components replaced by ±1e-30, so that the slab
// test's (plane − origin)·(1/d) is never 0·∞ (NaN) when the origin lies on a
// box's plane (an axis-aligned sun's rays). As bvh.rs's `safe_direction`.
vec3 bvh_safe_direction(vec3 d) {
    return vec3(abs(d.x) < 1e-30 ? 1e-30 : d.x, abs(d.y) < 1e-30 ? 1e-30 : d.y, abs(d.z) < 1e-30 ? 1e-30 : d.z);
}

// Where the ray enters the box [lo, hi] (t >= 0), or -1 when it misses it
// or only meets it beyond t_max.
float bvh_box(vec3 lo, vec3 hi, vec3 origin, vec3 inv_dir, float t_max) {
    vec3 t0 = (lo - origin) * inv_dir;
    vec3 t1 = (hi - origin) * inv_dir;
    vec3 near3 = min(t0, t1), far3 = max(t0, t1);
    float near = max(max(max(near3.x, near3.y), near3.z), 0.0);
    float far = min(min(min(far3.x, far3.y), far3.z), t_max);
    return near <= far ? near : -1.0;
}
// The same for node's box.
float bvh_slab(uint node, vec3 origin, vec3 inv_dir, float t_max) {
    vec3 lo = uintBitsToFloat(texelFetch(bvh_node_texels, int(2u * node)).xyz);
    vec3 hi = uintBitsToFloat(texelFetch(bvh_node_texels, int(2u * node + 1u)).xyz);
    return bvh_box(lo, hi, origin, inv_dir, t_max);
}

// Möller-Trumbore: the hit's (t, u, v) with t > 0, or t = -1.
vec3 bvh_triangle(uint slot, vec3 origin, vec3 dir) {
    vec3 v0 = tri_position(3u * slot).xyz;
    vec3 e1 = tri_position(3u * slot + 1u).xyz - v0;
    vec3 e2 = tri_position(3u * slot + 2u).xyz - v0;
    vec3 pv = cross(dir, e2);
    float det = dot(e1, pv);
    if (det == 0.0 || isinf(det) || isnan(det)) return vec3(-1.0);
    float inv_det = 1.0 / det;
    vec3 tv = origin - v0;
    float u = dot(tv, pv) * inv_det;
    if (u < 0.0 || u > 1.0) return vec3(-1.0);
    vec3 qv = cross(tv, e1);
    float v = dot(dir, qv) * inv_det;
    if (v < 0.0 || u + v > 1.0) return vec3(-1.0);
    float t = dot(e2, qv) * inv_det;
    return t > 0.0 ? vec3(t, u, v) : vec3(-1.0);
}

// The nearest hit with 0 < t < t_max (false: none). `any_hit` stops at the
// first (shadow rays).
bool bvh_intersect(vec3 origin, vec3 dir, float t_max, bool any_hit, out BvhHit hit) {
    hit = BvhHit(t_max, 0u, 0.0, 0.0);
    vec3 inv_dir = 1.0 / bvh_safe_direction(dir);
    uint stack[BVH_STACK];
    uint top = 1u;
    stack[0] = 0u;
    bool found = false;
    while (top > 0u) {
        uint node = stack[--top];
        uvec4 lo = texelFetch(bvh_node_texels, int(2u * node));
        uvec4 hi = texelFetch(bvh_node_texels, int(2u * node + 1u));
        if (bvh_box(uintBitsToFloat(lo.xyz), uintBitsToFloat(hi.xyz), origin, inv_dir, hit.t) < 0.0) continue;
        uint count = lo.w;
        uint first = hi.w;
        if (count > 0u) {
            for (uint slot = first; slot < first + count; ++slot) {
                vec3 tuv = bvh_triangle(slot, origin, dir);
                if (tuv.x > 0.0 && tuv.x < hit.t && trace_is_surface(slot, tuv.y, tuv.z)) {
                    hit = BvhHit(tuv.x, slot, tuv.y, tuv.z);
                    found = true;
                    if (any_hit) return true;
                }
            }
            continue;
        }
        float ta = bvh_slab(first, origin, inv_dir, hit.t);
        float tb = bvh_slab(first + 1u, origin, inv_dir, hit.t);
        // The farther child first on the stack, so the nearer is visited next.
        if (ta >= 0.0 && tb >= 0.0) {
            bool a_first = ta <= tb;
            stack[top++] = a_first ? first + 1u : first;
            stack[top++] = a_first ? first : first + 1u;
        } else if (ta >= 0.0) {
            stack[top++] = first;
        } else if (tb >= 0.0) {
            stack[top++] = first + 1u;
        }
    }
    return found;
}

#endif
