// Depth of field's thin-lens circle of confusion. CPU twin and the method: probe/display/depth_of_field.h.

// Distance along the view axis of a depth-buffer value; the skybox (depth 1) is at infinity
// (display::viewDistance; 1e30 stands for it here).
float viewDistance(float depth, float nearPlane, float farPlane) {
    if (depth >= 1.0) return 1e30;
    float z = depth * 2.0 - 1.0;
    return 2.0 * nearPlane * farPlane / (farPlane + nearPlane - z * (farPlane - nearPlane));
}

// Signed diameter in pixels: cocScale = A f / (S - f) in pixels (the limit at infinity), focus S.
float cocPixels(float distance, float focus, float cocScale) {
    return cocScale * (1.0 - focus / distance);
}
