// The vertex stage of the passes that need only a vertex's world position (lamp_depth.glsl,
// mirror_glass.glsl): the loader pre-transforms positions to world space.
#ifdef VERTEX_SHADER
layout(location = 0) in vec3 in_position;  // world space
uniform mat4 u_view_proj;
out vec3 v_world;

void main() {
    v_world = in_position;
    gl_Position = u_view_proj * vec4(in_position, 1.0);
}
#endif
