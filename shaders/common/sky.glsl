// Sky colour along a view direction: a gradient from horizon to zenith, a sun
// disc and a warm band near the sun at low elevations (the report's sunset tint).
vec3 sky_colour(vec3 dir, vec3 sun_dir) {
    float up = clamp(dir.y, -0.2, 1.0);
    float day = smoothstep(-0.15, 0.25, sun_dir.y);
    vec3 zenith = mix(vec3(0.005, 0.008, 0.02), vec3(0.06, 0.16, 0.55), day);
    vec3 horizon = mix(vec3(0.02, 0.02, 0.04), vec3(0.45, 0.55, 0.72), day);
    vec3 sky = mix(horizon, zenith, pow(max(up, 0.0), 0.6));
    float toward = max(dot(dir, sun_dir), 0.0);
    float sunset = (1.0 - abs(sun_dir.y)) * (1.0 - abs(sun_dir.y));
    sky += vec3(1.0, 0.45, 0.15) * sunset * pow(toward, 6.0) * 0.8;
    sky += vec3(8.0, 7.0, 5.5) * smoothstep(0.9995, 0.9999, toward) * step(0.0, sun_dir.y + 0.05);
    if (dir.y < 0.0) sky = mix(sky, horizon * 0.5, clamp(-dir.y * 5.0, 0.0, 1.0));
    return sky;
}
