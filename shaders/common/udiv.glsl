// Integer division without an integer division instruction. x86 has no
// vector integer division, so lavapipe turns a `/` or `%` of a varying uint
// into one scalar division per SIMD lane; the index arithmetic of the
// interleaving (five divisions per pixel and axis) cost more than a third of
// the 8x8 gather and more than half of the splats (issue 18, measured with
// the divisions replaced). Here the quotient comes from a float division,
// which is within one of the true one, and one step each way makes it exact.
#ifndef UDIV_GLSL
#define UDIV_GLSL

// ⌊n / d⌋, exact for 0 < d < 2^24, ⌊n / d⌋ < 2^20 and n + d < 2^32 (the
// float quotient then errs by under 2^20 · 2^-21: the floor is off by at
// most one); every use here divides pixel coordinates and image sizes.
// src/udiv.rs holds the same bounds, tests/udiv.rs checks it on the GPU.
uint udiv(uint n, uint d) {
    uint q = uint(float(n) / float(d));
    if (q * d > n) return q - 1u;
    if ((q + 1u) * d <= n) return q + 1u;
    return q;
}

// n mod d, under udiv's bounds.
uint umod(uint n, uint d) {
    return n - udiv(n, d) * d;
}

#endif
