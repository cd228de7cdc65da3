// Whether two neighbouring G-buffer samples (position: xyz, w the camera
// distance; normal: xyz, w = 0 for background) lie on one surface, for the
// discontinuity pass: both are geometry, their normals are within
// frame.edge_normal_cos, and the chord between them is perpendicular to
// the bisector of their normals within frame.same_surface_plane_tolerance ×
// their mean camera distance. A sphere's or a cylinder's chords are exactly
// perpendicular to it, so a curved surface is one surface however fast it
// turns per pixel (up to the normals' bound); two parallel surfaces at
// different depths, or a step, are not. Symmetric. The discontinuity pass
// marks an edge where it fails; the blur stops there.
#ifndef SURFACE_GLSL
#define SURFACE_GLSL
#include "frame.glsl"

bool same_surface(vec4 pa, vec4 na, vec4 pb, vec4 nb) {
    if (na.w == 0.0 || nb.w == 0.0) return false;
    vec3 ua = normalize(na.xyz), ub = normalize(nb.xyz);
    if (dot(ua, ub) < frame.edge_normal_cos) return false;
    vec3 bisector = ua + ub;
    // Opposite normals (allowed only by a cosine bound of −1): no bisector.
    if (dot(bisector, bisector) < 1e-6) return false;
    float chord = abs(dot(normalize(bisector), pb.xyz - pa.xyz));
    return chord <= frame.same_surface_plane_tolerance * 0.5 * (pa.w + pb.w);
}

#endif
