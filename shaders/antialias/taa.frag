// Temporal anti-aliasing on the tone-mapped image (after Karis 2014): each frame is drawn
// with the projection jittered by a sub-pixel Halton (2, 3) offset (systems.view_matrices),
// and blended into the history of earlier frames. The history is read where this pixel's
// surface was in the previous frame (reprojected by its depth and the camera's motion) and
// clamped to the colour range of this frame's 3x3 neighbourhood, so what moved or was
// uncovered does not leave a ghost. Where the history lies off screen, or there is none yet,
// the pixel is this frame's.
in vec2 v_uv;
uniform sampler2D t_source;      // this frame's tone-mapped colour, jittered
uniform sampler2D t_depth;       // its depth (the G-buffer's)
uniform sampler2D t_aa_history;  // the anti-aliased output of the previous frame
uniform mat4 u_inv_steady;       // this frame's inverse view-projection without the jitter
uniform mat4 u_prev_view_proj;   // the previous frame's, without its jitter
uniform float u_blend;           // weight of this frame (1/n of an n-frame average)
uniform int u_history;           // 0: no history yet (the first frame, a resize, a cut)
out vec4 o_colour;

void main() {
    vec2 px = 1.0 / vec2(textureSize(t_source, 0));
    vec3 cur = texture(t_source, v_uv).rgb;
    vec3 lo = cur, hi = cur;
    // the nearest surface of the neighbourhood carries an edge's motion (Karis 2014)
    vec2 dpx = 1.0 / vec2(textureSize(t_depth, 0));
    float depth = texture(t_depth, v_uv).r;
    for (int y = -1; y <= 1; ++y)
        for (int x = -1; x <= 1; ++x) {
            if (x == 0 && y == 0)
                continue;
            vec3 c = texture(t_source, v_uv + vec2(x, y) * px).rgb;
            lo = min(lo, c);
            hi = max(hi, c);
            depth = min(depth, texture(t_depth, v_uv + vec2(x, y) * dpx).r);
        }
    if (u_history == 0) {
        o_colour = vec4(cur, 1.0);
        return;
    }
    // the surface's world position and where the previous frame saw it, both without the
    // jitter: the output is the unjittered picture, so a still camera reads the history at
    // this very pixel (through the jittered matrix it would read it up to half a pixel off
    // every frame, and the bilinear fetches would blur it more and more)
    vec4 world = u_inv_steady * vec4(v_uv * 2.0 - 1.0, depth * 2.0 - 1.0, 1.0);
    world /= world.w;
    vec4 prev = u_prev_view_proj * vec4(world.xyz, 1.0);
    vec2 uv = prev.xy / prev.w * 0.5 + 0.5;
    if (prev.w <= 0.0 || any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) {
        o_colour = vec4(cur, 1.0);
        return;
    }
    vec3 hist = clamp(texture(t_aa_history, uv).rgb, lo, hi);
    o_colour = vec4(mix(hist, cur, u_blend), 1.0);
}
