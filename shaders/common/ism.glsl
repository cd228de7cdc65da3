// Imperfect shadow maps (Ritschel et al. 2008): each VPL's hemisphere over
// its normal, as a paraboloid map (Brabec et al. 2002) of ism_size² texels,
// VPL i's at ism_map_index(i, ·) of one buffer. A texel holds the distance
// from the VPL to the nearest point seen through it. shaders/ism.comp renders the maps from points,
// visibility.glsl looks a receiver up in them.
#ifndef ISM_GLSL
#define ISM_GLSL
#include "frame.glsl"
#include "basis.glsl"
#include "ray_offset.glsl"

// A map's texel: a distance whose three lowest mantissa bits hold the
// pyramid level its value came from (0: a point of its own; k: the pull's
// level k, a mean over 2^k × 2^k texels), which the lookup's bias grows
// with. The distance loses at most 7 ulps (4e-7 relative). +∞ (empty) has
// zero low bits and stays +∞.
float ism_texel(float distance, uint level) {
    return uintBitsToFloat((floatBitsToUint(distance) & ~7u) | level);
}

uint ism_texel_level(float texel) {
    return isinf(texel) ? 0u : floatBitsToUint(texel) & 7u;
}

// The sine of the largest angle between a VPL's stored normal and its
// surface's: RGBA16F components are within 2^-11 of the unit normal's, an
// angle under 8.5e-4 rad; twice that.
const float ISM_PLANE_SINE = 1.0 / 512.0;

// The ulps of each coordinate of p (ray_offset.glsl's ulp_of).
vec3 ism_ulps(vec3 p) {
    return vec3(ulp_of(p.x), ulp_of(p.y), ulp_of(p.z));
}

// Whether the point q (at distance d from the VPL at p, unit normal n)
// lies on the VPL's own tangent plane within the rounding of both points
// and the normal's quantisation. Such a point lands at the map's rim, in
// the direction of the receivers at the VPL's horizon, and would shadow
// them falsely (the contact between the VPL's surface and another, the
// light SII exists to show); whatever it could hide, it hides within
// 0.11° of the horizon, where the VPL's cosine is below 2e-3.
// `p_ulps`: ism_ulps(p), the same for every point of the VPL's map.
bool ism_on_own_plane(vec3 q, vec3 p, vec3 p_ulps, vec3 n, float d) {
    vec3 rounding = p_ulps + ism_ulps(q);
    return dot(q - p, n) <= d * ISM_PLANE_SINE + OFFSET_ULPS * dot(abs(n), rounding);
}

// A 2x2 block's gaps: the points whose three siblings are all points
// nearer than them by more than a quarter and frame.ism_bias — background
// seen through a hole in a sparsely sampled occluder, which the receivers
// behind it would otherwise be lit through.
bvec4 ism_gaps(vec4 d) {
    vec4 others = vec4(max(d.y, max(d.z, d.w)), max(d.x, max(d.z, d.w)), max(d.x, max(d.y, d.w)), max(d.x, max(d.y, d.z)));
    // An empty sibling makes `others` +∞: no gap.
    bvec4 farther = greaterThan(d, 1.25 * others + frame.ism_bias);
    bvec4 finite = not(isinf(d));
    return bvec4(farther.x && finite.x, farther.y && finite.y, farther.z && finite.z, farther.w && finite.w);
}

// Where q lies in the map of a VPL at p (unit normal n, tangents t, b of
// tangent_basis, the map's axes): the texel of its tile (in [0, ism_size)²) and its distance,
// or false where q is not in front of the VPL (nothing it lights is there).
bool ism_project_in(vec3 q, vec3 p, vec3 n, vec3 t, vec3 b, out ivec2 texel, out float distance) {
    vec3 v = q - p;
    distance = length(v);
    float z = dot(v, n);
    if (!(z > 0.0)) return false;
    // The paraboloid's projection: the hemisphere onto the unit disc.
    vec2 uv = vec2(dot(v, t), dot(v, b)) / (distance + z);
    int size = int(frame.ism_size);
    texel = clamp(ivec2(floor((uv * 0.5 + 0.5) * float(size))), ivec2(0), ivec2(size - 1));
    return true;
}

bool ism_project(vec3 q, vec3 p, vec3 n, out ivec2 texel, out float distance) {
    vec3 t, b;
    tangent_basis(n, t, b);
    return ism_project_in(q, p, n, t, b, texel, distance);
}

// Floats of one VPL's map in the maps buffer: its size² texels, then the
// pull-push pyramid's coarser levels, (4 size² − 1)/3 in all.
uint ism_map_texels() {
    return frame.ism_map_texels;
}

// The index in the maps buffer of `texel` of VPL i's map.
uint ism_map_index(uint i, ivec2 texel) {
    return i * ism_map_texels() + (uint(texel.y) << findMSB(frame.ism_size)) + uint(texel.x);
}

#endif
