// A particle as a camera-facing quad that exactly covers its sphere's silhouette; the
// fragment shader ray-casts the sphere (impostor). One instance per float4 particle
// (xyz position, w age; w < 0: not spawned, drawn nowhere).
in vec2 in_corner;
in vec4 in_particle;
uniform mat4 u_view;
uniform mat4 u_proj;
uniform float u_radius;
out vec3 v_pos;            // view-space point on the quad
flat out vec3 v_centre;    // view-space sphere centre

void main() {
    vec3 c = (u_view * vec4(in_particle.xyz, 1.0)).xyz;
    v_centre = c;
    float d2 = dot(c, c);
    if (in_particle.w < 0.0 || d2 <= u_radius * u_radius * 1.01) {
        v_pos = c;
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);  // outside the clip volume
        return;
    }
    vec3 w = c / sqrt(d2);
    vec3 up = abs(w.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    vec3 u = normalize(cross(w, up));
    vec3 v = cross(u, w);
    // the silhouette cone cuts the plane through c normal to w in a circle of this radius
    float half_size = u_radius * sqrt(d2 / (d2 - u_radius * u_radius)) * 1.02;
    v_pos = c + (u * in_corner.x + v * in_corner.y) * half_size;
    gl_Position = u_proj * vec4(v_pos, 1.0);
}
