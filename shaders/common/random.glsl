#ifndef RANDOM_GLSL
#define RANDOM_GLSL
// The ground truth's random numbers: a key per (pixel, sample), hashed
// into streams of uniform numbers. tests/groundtruth.rs checks the keys on
// the GPU through shaders/random_probe.comp.

// PCG hash (Jarzynski and Olano 2020). Every step is a bijection of the 32-bit
// integers (an odd multiply-add, a right xorshift, an odd multiply, a right
// xorshift), so distinct inputs give distinct outputs.
uint pcg(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// The key of sample k of pixel p in an image `width` pixels wide. The pixel
// is hashed by its index y·width + x, which is injective (up to 2^32
// pixels), so that for every k no two pixels share a key: hashing x + pcg(y)
// was not (5,566 pixels of a 2560x1440 image shared a whole sequence). The
// sample index is hashed before it meets the pixel's hash, so that a plain
// XOR does not pair pixels whose hashes differ only in the low bits.
uint sample_key(uvec2 p, uint width, uint k, uint seed) {
    return pcg(pcg(p.y * width + p.x) ^ pcg(k + pcg(seed)));
}

// Two uniform numbers in [0, 1) of stream `stream` of a sample's key.
vec2 key_random2(uint key, uint stream) {
    uint h = pcg(key + stream * 0x68bc21ebu);
    uint g = pcg(h ^ 0x9e3779b9u);
    return vec2(h >> 8, g >> 8) * (1.0 / 16777216.0);
}

#endif
