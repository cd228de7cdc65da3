// lavapipe's loop limiter (llvmpipe, Mesa 22.3): every loop of a shader
// function ends once all of its loops together have iterated 65535 times
// (gallivm's LP_MAX_TGSI_LOOP_ITERATIONS), and the shader carries on after
// them; a fragment shader's function shades a 4x4 block, whose pixels
// share it. A cut inside a traversal does not show in the loops around it.
#ifndef LOOP_LIMIT_GLSL
#define LOOP_LIMIT_GLSL

// Whether the limiter is spent: then every loop ends after one iteration,
// so this loop of two runs one. `zero`: a value that is 0 when the shader
// runs but not to the compiler, which would unroll a constant loop.
bool loop_limit_spent(uint zero) {
    uint ran = 0u;
    for (uint j = 0u; j < 2u + zero; ++j) ran += 1u;
    return ran != 2u;
}

#endif
