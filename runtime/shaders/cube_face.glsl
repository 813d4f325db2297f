// Which texel a cube-map lookup reads, for cube maps stored as six layers of a 2D texture
// array. Hand-written because moderngl has no cube-map arrays, and one array of all the lamps'
// faces is much cheaper to sample than an array of cube samplers indexed per lamp (which a
// software rasterizer turns into a branch over every sampler at every tap).
// The rule is OpenGL 4.5's, table 8.19: the major axis picks the face, then
// s = (s_c / |m| + 1) / 2, t = (t_c / |m| + 1) / 2. Faces in the OpenGL / KTX2 order
// +X, -X, +Y, -Y, +Z, -Z. Pinned against GL's own cube lookup by tests/runtime/test_cube_face.py.
#ifndef CUBE_FACE_GLSL
#define CUBE_FACE_GLSL

// (s, t, face) for direction r (any length but zero).
vec3 cube_face_coord(vec3 r) {
    vec3 a = abs(r);
    float m, sc, tc, face;
    if (a.x >= a.y && a.x >= a.z) {
        m = a.x;
        face = r.x >= 0.0 ? 0.0 : 1.0;
        sc = r.x >= 0.0 ? -r.z : r.z;
        tc = -r.y;
    } else if (a.y >= a.z) {
        m = a.y;
        face = r.y >= 0.0 ? 2.0 : 3.0;
        sc = r.x;
        tc = r.y >= 0.0 ? r.z : -r.z;
    } else {
        m = a.z;
        face = r.z >= 0.0 ? 4.0 : 5.0;
        sc = r.z >= 0.0 ? r.x : -r.x;
        tc = -r.y;
    }
    return vec3(0.5 * (sc / m + 1.0), 0.5 * (tc / m + 1.0), face);
}

#endif  // CUBE_FACE_GLSL
