// Fast approximate anti-aliasing on the tone-mapped image, after Lottes' FXAA 3.11
// (quality variant): find where the luma changes sharply, tell a horizontal edge from a
// vertical one, walk along it both ways to its ends, and move the sample across the edge
// by how far this pixel lies from the nearer end (the edge's staircase becomes a ramp);
// a pixel much unlike its neighbourhood (a one-pixel speck) is blended towards it too.
in vec2 v_uv;
uniform sampler2D t_source;
uniform float u_edge_threshold;      // contrast, relative to the local maximum, that is an edge
uniform float u_edge_threshold_min;  // the least contrast that is an edge (dark areas)
uniform float u_subpixel;            // 0: edges only .. 1: specks blended fully
out vec4 o_colour;

const int SEARCH_STEPS = 10;
const float STEP_SIZE[SEARCH_STEPS] = float[](1.0, 1.0, 1.0, 1.0, 1.5, 2.0, 2.0, 2.0, 4.0, 8.0);

float luma(vec3 srgb) { return dot(srgb, vec3(0.299, 0.587, 0.114)); }
float luma_at(vec2 uv) { return luma(textureLod(t_source, uv, 0.0).rgb); }

void main() {
    vec2 px = 1.0 / vec2(textureSize(t_source, 0));
    vec4 centre = textureLod(t_source, v_uv, 0.0);
    float m = luma(centre.rgb);
    float n = luma_at(v_uv + vec2(0.0, px.y)), s = luma_at(v_uv - vec2(0.0, px.y));
    float e = luma_at(v_uv + vec2(px.x, 0.0)), w = luma_at(v_uv - vec2(px.x, 0.0));
    float hi = max(max(max(n, s), max(e, w)), m);
    float lo = min(min(min(n, s), min(e, w)), m);
    float range = hi - lo;
    // an else, not a return: llvmpipe skips a block that no pixel of a group takes
    if (range < max(u_edge_threshold_min, hi * u_edge_threshold)) {
        o_colour = centre;
    } else {
        float nw = luma_at(v_uv + vec2(-px.x, px.y)), ne = luma_at(v_uv + px);
        float sw = luma_at(v_uv - px), se = luma_at(v_uv + vec2(px.x, -px.y));
        // a speck: how far the centre is from its 3x3 neighbourhood's mean, over the range
        float around = (2.0 * (n + s + e + w) + nw + ne + sw + se) / 12.0;
        float speck = clamp(abs(around - m) / range, 0.0, 1.0);
        speck = (-2.0 * speck + 3.0) * speck * speck;
        float sub = speck * speck * u_subpixel;
        // which way the edge runs: the stronger second difference across rows or columns
        float across_rows = abs(nw - 2.0 * w + sw) + 2.0 * abs(n - 2.0 * m + s) + abs(ne - 2.0 * e + se);
        float across_cols = abs(nw - 2.0 * n + ne) + 2.0 * abs(w - 2.0 * m + e) + abs(sw - 2.0 * s + se);
        bool horizontal = across_cols >= across_rows;  // luma changes from row to row
        float l1 = horizontal ? s : w, l2 = horizontal ? n : e;  // the two sides
        float g1 = l1 - m, g2 = l2 - m;
        bool first = abs(g1) >= abs(g2);  // the steeper side is where the edge lies
        float gradient = 0.25 * max(abs(g1), abs(g2));
        float step_across = horizontal ? px.y : px.x;
        float edge_luma = 0.5 * (m + (first ? l1 : l2));
        if (first)
            step_across = -step_across;
        vec2 along = horizontal ? vec2(px.x, 0.0) : vec2(0.0, px.y);
        vec2 on_edge = v_uv + (horizontal ? vec2(0.0, 0.5 * step_across)
                                          : vec2(0.5 * step_across, 0.0));
        // walk both ways until the luma along the edge leaves its average by a quarter of
        // the gradient: there the edge ends
        vec2 uv1 = on_edge - along, uv2 = on_edge + along;
        float end1 = luma_at(uv1) - edge_luma, end2 = luma_at(uv2) - edge_luma;
        bool done1 = abs(end1) >= gradient, done2 = abs(end2) >= gradient;
        for (int i = 1; i < SEARCH_STEPS && !(done1 && done2); ++i) {
            if (!done1) {
                uv1 -= along * STEP_SIZE[i];
                end1 = luma_at(uv1) - edge_luma;
                done1 = abs(end1) >= gradient;
            }
            if (!done2) {
                uv2 += along * STEP_SIZE[i];
                end2 = luma_at(uv2) - edge_luma;
                done2 = abs(end2) >= gradient;
            }
        }
        float d1 = horizontal ? v_uv.x - uv1.x : v_uv.y - uv1.y;
        float d2 = horizontal ? uv2.x - v_uv.x : uv2.y - v_uv.y;
        bool nearer1 = d1 < d2;
        float offset = 0.5 - min(d1, d2) / (d1 + d2);
        // only where the nearer end goes the other way from the centre is this pixel on the
        // staircase's step (else it is the flat part: no move)
        bool centre_darker = m < edge_luma;
        bool steps = ((nearer1 ? end1 : end2) < 0.0) != centre_darker;
        float shift = max(steps ? offset : 0.0, sub);
        vec2 uv = v_uv + (horizontal ? vec2(0.0, shift * step_across)
                                     : vec2(shift * step_across, 0.0));
        o_colour = vec4(textureLod(t_source, uv, 0.0).rgb, centre.a);
    }
}
