// Bloom's bright pass written by the scene passes themselves, to a second colour attachment, in
// the variant with PROBE_BRIGHT_OUTPUT (when bloom, streaks or the lens flare are on): one write
// per fragment instead of a full-screen pass that reads the scene back (render_bench, 720p: 2-4 ms).
// Its value is lib/bloom.glsl's brightPass of the colour the fragment writes.
#include "lib/bloom.glsl"
#ifdef PROBE_BRIGHT_OUTPUT
layout(location = 1) out vec4 brightColor;
uniform float brightThreshold;
void writeBright(vec3 c) {
  brightColor = vec4(brightPass(c, brightThreshold), 1.0);
}
#else
void writeBright(vec3 c) {}
#endif
