// The split layout of the interleaving pattern frame.interleave_pattern on the
// indirect buffer (src/interleave.rs, `Axis`): sub-buffer (i, j) holds the
// pixels x ≡ i (mod N), y ≡ j (mod M) in order, its tile starting at
// i·⌊W/N⌋ + min(i, W mod N) (the first W mod N tiles one pixel wider).
#ifndef INTERLEAVE_GLSL
#define INTERLEAVE_GLSL
#include "frame.glsl"
#include "udiv.glsl"

uint interleave_split(uint x, uint size, uint n) {
    uint a = udiv(x, n), i = x - a * n;
    uint q = udiv(size, n);
    return i * q + min(i, size - q * n) + a;
}

uint interleave_unsplit(uint s, uint size, uint n) {
    uint q = udiv(size, n), r = size - q * n;
    uint wide = r * (q + 1u);
    uint i, a;
    if (s < wide) {
        i = udiv(s, q + 1u);
        a = s - i * (q + 1u);
    } else {
        uint narrow = max(q, 1u);
        uint k = udiv(s - wide, narrow);
        i = r + k;
        a = s - wide - k * narrow;
    }
    return a * n + i;
}

// Where indirect pixel p lies in the split buffer.
ivec2 split_pixel(ivec2 p) {
    uvec2 size = frame.indirect_size, n = frame.interleave_pattern;
    return ivec2(interleave_split(uint(p.x), size.x, n.x), interleave_split(uint(p.y), size.y, n.y));
}

// The indirect pixel at split-buffer pixel s.
ivec2 unsplit_pixel(ivec2 s) {
    uvec2 size = frame.indirect_size, n = frame.interleave_pattern;
    return ivec2(interleave_unsplit(uint(s.x), size.x, n.x), interleave_unsplit(uint(s.y), size.y, n.y));
}

#endif
