// Shared by the fluid passes: sphere ray casts and eye depth from the depth buffer.
uniform mat4 u_proj;

// Eye depth (metres in front of the camera) of a window-space depth value.
float eye_depth(float window_z) {
    float ndc = window_z * 2.0 - 1.0;
    return u_proj[3][2] / (ndc + u_proj[2][2]);
}

// The view ray through v_pos hits the sphere (centre c, radius r) at t0 (entry) and t1.
// Returns false when it misses.
bool hit_sphere(vec3 pos, vec3 c, float r, out vec3 entry, out float chord) {
    vec3 d = normalize(pos);
    float b = dot(d, c);
    float disc = b * b - (dot(c, c) - r * r);
    if (disc <= 0.0)
        return false;
    float s = sqrt(disc);
    entry = d * (b - s);
    chord = 2.0 * s;
    return true;
}
