// Night vision (a Purkinje shift): in dim light the eye's rods take over from its cones, so
// colours fade towards one blue-tinted brightness and reds darken first. The exposed HDR
// colour is blended towards its scotopic brightness (the rods' response, which peaks at
// 507 nm: almost nothing from red) in a blue tint, fully below NIGHT_VISION_LOW and not at
// all above NIGHT_VISION_HIGH (exposed luminance, where the ACES curve gives about 1 and
// 30 levels of 8-bit sRGB). u_night_vision: 0 off .. 1 full, times how far the frame is into the
// night (an eye adapted to daylight sees dark shadows in colour).
uniform float u_night_vision;
const float NIGHT_VISION_LOW = 0.004;
const float NIGHT_VISION_HIGH = 0.06;
vec3 night_vision(vec3 c) {
    float l = dot(c, vec3(0.2126, 0.7152, 0.0722));
    float rods = dot(c, vec3(0.02, 0.56, 0.42));
    const vec3 TINT = vec3(0.55, 0.80, 1.40) / 0.7902;  // luminance 1: only the hue shifts
    float w = u_night_vision * (1.0 - smoothstep(NIGHT_VISION_LOW, NIGHT_VISION_HIGH, l));
    return mix(c, rods * TINT, w);
}
