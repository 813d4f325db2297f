// tests/runtime/test_cube_face.py: for each direction, the value GL's own cube lookup reads
// and the value cube_face_coord (runtime/shaders/cube_face.glsl, prepended) reads from the same
// faces stored as a 2D array.
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer Dirs { vec4 dirs[]; };
layout(std430, binding = 1) writeonly buffer Out { vec2 values[]; };
uniform samplerCube u_cube;
uniform sampler2DArray u_array;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= uint(dirs.length())) return;
    vec3 r = dirs[i].xyz;
    vec3 c = cube_face_coord(r);
    values[i] = vec2(texture(u_cube, r).r, texture(u_array, c).r);
}
