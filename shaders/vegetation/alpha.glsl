// Material texture lookup and the report's alpha test: when the dissolve factor d
// is not 1 and the texel's alpha is at most d, the fragment is not drawn.
uniform sampler2DArray t_vegetation_textures;
uniform int u_layer;      // -1: no texture
uniform float u_dissolve; // MTL `d`

vec4 material_texel(vec2 uv) {
    if (u_layer < 0) {
        return vec4(1.0);
    }
    return texture(t_vegetation_textures, vec3(uv, float(u_layer)));
}

bool dissolved(float alpha) {
    return u_dissolve != 1.0 && alpha <= u_dissolve;
}
