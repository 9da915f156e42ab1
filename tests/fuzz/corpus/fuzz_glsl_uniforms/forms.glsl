uniform highp float a, b[2] = float[](1.0, 2.0), c;
layout(std140) uniform Block { float m; } block;
/* uniform float x; */ uniform vec3 taps[N];