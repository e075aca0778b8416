// The night sky: a procedural star field turning about the celestial pole with the time of
// day, and the moon, a sphere lit by the sun (its phase), over a faint night glow.
uniform float u_time_of_day;
uniform vec3 u_moon_dir;
uniform float u_moon_size;  // angular radius, radians

vec3 hash33(vec3 p) {
    p = fract(p * vec3(0.1031, 0.1030, 0.0973));
    p += dot(p, p.yxz + 33.33);
    return fract((p.xxy + p.yxx) * p.zyx);
}
vec3 stars(vec3 dir, float pixel) {
    float a = u_time_of_day * 2.0 * PI;
    vec3 axis = normalize(vec3(0.0, 0.8, -0.6));  // the pole, tilted like a mid latitude
    vec3 d = dir * cos(a) + cross(axis, dir) * sin(a) + axis * dot(axis, dir) * (1.0 - cos(a));
    const float SCALE = 160.0;
    vec3 g = d * SCALE;
    vec3 cell = floor(g);
    vec3 h = hash33(cell);
    if (h.x < 0.96)
        return vec3(0.0);
    vec3 centre = cell + 0.25 + 0.5 * hash33(cell + 17.0);
    float dist = length(g - centre) / SCALE;  // radians, roughly
    float radius = max(1.2 * pixel, 0.0008);  // two pixels across: a star survives FXAA
    float bright = pow(h.y, 6.0) * 2.5 + 0.15;
    vec3 tint = mix(vec3(0.8, 0.85, 1.0), vec3(1.0, 0.85, 0.7), h.z);
    return tint * bright * smoothstep(radius, 0.0, dist);
}
// the moon's disc along dir: radiance (0 off the disc), lit by the sun on its near side
vec3 moon(vec3 dir, vec3 sun) {
    float c = dot(dir, u_moon_dir);
    if (c < cos(u_moon_size))  // off the disc, without an acos per pixel
        return vec3(0.0);
    vec3 right = normalize(cross(u_moon_dir, vec3(0.0, 1.0, 0.0)) + vec3(1e-5, 0.0, 0.0));
    vec3 up = cross(right, u_moon_dir);
    vec2 q = vec2(dot(dir - u_moon_dir, right), dot(dir - u_moon_dir, up)) / u_moon_size;
    vec3 n = normalize(q.x * right + q.y * up - sqrt(max(0.0, 1.0 - dot(q, q))) * u_moon_dir);
    float lit = max(dot(n, sun), 0.0);
    float maria = 0.75 + 0.25 * value_noise(q * 3.0 + 5.0);
    float edge = smoothstep(1.0, 0.9, length(q));
    return vec3(0.9, 0.92, 1.0) * (lit * maria * 1.4 + 0.01) * edge;
}
