// Imperfect shadow maps (Ritschel et al. 2008): each VPL's hemisphere over
// its normal, as a paraboloid map (Brabec et al. 2002) of ism_size² texels,
// VPL i's at ism_map_index(i, ·) of one buffer. A texel holds the distance
// from the VPL to the nearest point seen through it. shaders/ism.comp renders the maps from points,
// visibility.glsl looks a receiver up in them.
#ifndef ISM_GLSL
#define ISM_GLSL
#include "frame.glsl"
#include "basis.glsl"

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
