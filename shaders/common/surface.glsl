// Whether two G-buffer samples (position: xyz, w the camera distance;
// normal: xyz, w = 0 for background) lie on one surface: both are
// geometry, their normals are within frame.same_surface_normal_cos, and
// each lies within frame.same_surface_plane_tolerance × its camera
// distance of the other's tangent plane. Symmetric. The discontinuity pass
// marks an edge where it fails; the blur stops there.
#ifndef SURFACE_GLSL
#define SURFACE_GLSL
#include "frame.glsl"

bool same_surface(vec4 pa, vec4 na, vec4 pb, vec4 nb) {
    if (na.w == 0.0 || nb.w == 0.0) return false;
    vec3 ua = normalize(na.xyz), ub = normalize(nb.xyz);
    if (dot(ua, ub) < frame.same_surface_normal_cos) return false;
    vec3 d = pb.xyz - pa.xyz;
    float tolerance = frame.same_surface_plane_tolerance;
    return abs(dot(ua, d)) <= tolerance * pa.w && abs(dot(ub, d)) <= tolerance * pb.w;
}

#endif
