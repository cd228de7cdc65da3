// Two unit vectors t, b completing the unit vector n to an orthonormal
// basis (Duff et al. 2017: continuous, no division by a small number).
// The RSM gather's cap, the ground truth's sampling, the ISM maps' axes and
// SII's splat bounds all use it.
#ifndef BASIS_GLSL
#define BASIS_GLSL

void tangent_basis(vec3 n, out vec3 t, out vec3 b) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float m = n.x * n.y * a;
    t = vec3(1.0 + s * n.x * n.x * a, s * m, -s * n.x);
    b = vec3(m, s + n.y * n.y * a, -n.y);
}

#endif
