// A static terrain mesh with per-vertex normal, albedo and material id.
in vec3 in_position;
in vec3 in_normal;
in vec3 in_albedo;
in float in_material;

uniform mat4 u_view_proj;

out vec3 v_normal;
out vec3 v_albedo;
out float v_material;

void main() {
    v_normal = in_normal;
    v_albedo = in_albedo;
    v_material = in_material;
    gl_Position = u_view_proj * vec4(in_position, 1.0);
}
