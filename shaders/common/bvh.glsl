// The ground truth's scene: its BVH (src/trace/bvh.rs builds and mirrors
// it), the triangles in BVH order, their shading data and materials, and
// the base-colour texels (sampled by hand: bilinear at level 0, repeat).
// Set 1, bindings 2-6 of every pass that traces.
#ifndef BVH_GLSL
#define BVH_GLSL

// Inner node (count 0): children at first and first + 1; leaf: triangles
// first .. first + count - 1. A scene without triangles has one leaf holding
// one degenerate (all-zero) triangle, which no ray hits.
struct BvhNode {
    vec3 min_corner;
    uint count;
    vec3 max_corner;
    uint first;
};
layout(set = 1, binding = 2, std430) readonly buffer BvhNodes { BvhNode bvh_nodes[]; };
// Per triangle slot: its three vertices (w unused).
layout(set = 1, binding = 3, std430) readonly buffer TriPositions { vec4 tri_positions[]; };
// Per triangle slot: normals with u (xyz, w) at its three vertices, then
// (v0, v1, v2, material index as bits).
layout(set = 1, binding = 4, std430) readonly buffer TriShading { vec4 tri_shading[]; };
struct TraceMaterial {
    vec4 base_color_factor;
    // First texel in `texels`, size; width 0: no texture.
    uint texel_offset;
    uint width;
    uint height;
    uint _pad;
};
layout(set = 1, binding = 5, std430) readonly buffer Materials { TraceMaterial trace_materials[]; };
// RGBA8, sRGB-encoded colour, red in the low byte.
layout(set = 1, binding = 6, std430) readonly buffer Texels { uint texels[]; };

// Most levels the stack holds (src/trace/bvh.rs's MAX_DEPTH refuses deeper builds).
#define BVH_STACK 64

struct BvhHit {
    float t;
    uint slot;
    float u;
    float v;
};

// The direction with zero components replaced by ±1e-30, so that the slab
// test's (plane − origin)·(1/d) is never 0·∞ (NaN) when the origin lies on a
// box's plane (an axis-aligned sun's rays). As bvh.rs's `safe_direction`.
vec3 bvh_safe_direction(vec3 d) {
    return vec3(abs(d.x) < 1e-30 ? 1e-30 : d.x, abs(d.y) < 1e-30 ? 1e-30 : d.y, abs(d.z) < 1e-30 ? 1e-30 : d.z);
}

// Where the ray enters the box (t >= 0), or -1 when it misses it or only
// meets it beyond t_max.
float bvh_slab(uint node, vec3 origin, vec3 inv_dir, float t_max) {
    vec3 t0 = (bvh_nodes[node].min_corner - origin) * inv_dir;
    vec3 t1 = (bvh_nodes[node].max_corner - origin) * inv_dir;
    vec3 lo = min(t0, t1), hi = max(t0, t1);
    float near = max(max(max(lo.x, lo.y), lo.z), 0.0);
    float far = min(min(min(hi.x, hi.y), hi.z), t_max);
    return near <= far ? near : -1.0;
}

// Möller-Trumbore: the hit's (t, u, v) with t > 0, or t = -1.
vec3 bvh_triangle(uint slot, vec3 origin, vec3 dir) {
    vec3 v0 = tri_positions[3u * slot].xyz;
    vec3 e1 = tri_positions[3u * slot + 1u].xyz - v0;
    vec3 e2 = tri_positions[3u * slot + 2u].xyz - v0;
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
        if (bvh_slab(node, origin, inv_dir, hit.t) < 0.0) continue;
        uint first = bvh_nodes[node].first;
        uint count = bvh_nodes[node].count;
        if (count > 0u) {
            for (uint slot = first; slot < first + count; ++slot) {
                vec3 tuv = bvh_triangle(slot, origin, dir);
                if (tuv.x > 0.0 && tuv.x < hit.t) {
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

float srgb_to_linear(float c) {
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

vec4 trace_texel(TraceMaterial m, ivec2 t) {
    int w = int(m.width), h = int(m.height);
    t = ivec2(((t.x % w) + w) % w, ((t.y % h) + h) % h);
    uint rgba = texels[m.texel_offset + uint(t.y * w + t.x)];
    vec4 c = vec4(rgba & 0xffu, (rgba >> 8) & 0xffu, (rgba >> 16) & 0xffu, rgba >> 24) / 255.0;
    return vec4(srgb_to_linear(c.r), srgb_to_linear(c.g), srgb_to_linear(c.b), c.a);
}

// The albedo at a hit: the base-colour factor times its texture, bilinear
// at level 0 with repeat wrapping (the rasterised passes filter the mip
// chain; a ray hit has no footprint), clamped to [0, 1] as they do.
vec3 trace_albedo(uint material, vec2 uv) {
    TraceMaterial m = trace_materials[material];
    vec4 c = m.base_color_factor;
    if (m.width > 0u) {
        vec2 st = uv * vec2(m.width, m.height) - 0.5;
        ivec2 i = ivec2(floor(st));
        vec2 f = st - floor(st);
        vec4 a = mix(trace_texel(m, i), trace_texel(m, i + ivec2(1, 0)), f.x);
        vec4 b = mix(trace_texel(m, i + ivec2(0, 1)), trace_texel(m, i + ivec2(1, 1)), f.x);
        c *= mix(a, b, f.y);
    }
    return clamp(c.rgb, 0.0, 1.0);
}

#endif
