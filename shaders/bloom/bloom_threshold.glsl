// The bloom threshold: hard (the report's bright pass: a pixel over the threshold
// passes whole) or with a soft knee (Jimenez 2014 / Karis: a quadratic ramp around it).
float bloom_luminance(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }

vec3 bloom_bright(vec3 c, float threshold, float knee) {
    float l = max(bloom_luminance(c), 1e-6);
    if (knee <= 0.0)
        return l > threshold ? c : vec3(0.0);
    float k = threshold * knee + 1e-5;
    float soft = clamp(l - threshold + k, 0.0, 2.0 * k);
    soft = soft * soft / (4.0 * k);
    return c * max(soft, l - threshold) / l;
}
