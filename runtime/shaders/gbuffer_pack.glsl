// The G-buffer's packing (runtime/gbuffer.py LAYOUT, which decodes it in numpy too): a Surface
// (pbr_lighting.glsl) and its light class in three targets, where one a value took seven.
// Each target costs a software rasterizer a masked store per partly covered block of every
// draw, whatever its format, so fewer targets is what makes the pass cheaper:
//   g_world_ao   RGBA32F   world position (m), ambient occlusion: as they are
//   g_normals    RGBA32UI  shading, geometric and face normals (octahedral, 2 x snorm16
//                          each), perceptual roughness and metallic (unorm16)
//   g_material   RGBA32UI  base colour (unorm16), lightmap E / pi (half floats), and the bits:
//                          lamp mask (0-7), light class (8-10), lightmapped (11)
// Unit vectors keep about 3e-5 rad, colours 1/65535, the lightmap 11 bits: below what an
// 8-bit frame shows. pbr.glsl classifies the unpacked values and sets the lamp bits from
// them (with_light_bits), so they agree with what the lighting pass reads.
#ifndef GBUFFER_PACK_GLSL
#define GBUFFER_PACK_GLSL
#include "pbr_lighting.glsl"
#ifdef FRAGMENT_SHADER

// Octahedral unit vectors (Cigolle et al. 2014, "A Survey of Efficient Representations for
// Independent Unit Vectors", JCGT 3(2)): the octahedron |x|+|y|+|z| = 1 unfolded onto [-1, 1]^2.
vec2 oct_sign(vec2 v) {
    return vec2(v.x >= 0.0 ? 1.0 : -1.0, v.y >= 0.0 ? 1.0 : -1.0);
}

vec2 oct_encode(vec3 n) {
    n /= abs(n.x) + abs(n.y) + abs(n.z);
    return n.z >= 0.0 ? n.xy : (1.0 - abs(n.yx)) * oct_sign(n.xy);
}

vec3 oct_decode(vec2 e) {
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    float fold = max(-n.z, 0.0);
    n.xy -= fold * oct_sign(n.xy);
    return normalize(n);
}

uint pack_unit(vec3 n) {
    return packSnorm2x16(oct_encode(n));
}

vec3 unpack_unit(uint bits) {
    return oct_decode(unpackSnorm2x16(bits));
}

// The sun's receiver plane: the triangle's normal, or the geometric one where the derivatives
// gave none (shadow.glsl sun_shadow falls back the same way).
vec3 face_direction(Surface s) {
    return dot(s.face, s.face) > 0.0 ? normalize(s.face) : s.Ng;
}

uvec4 pack_normals(Surface s) {
    return uvec4(pack_unit(s.N), pack_unit(s.Ng), pack_unit(face_direction(s)),
                 packUnorm2x16(vec2(s.roughness, s.metallic)));
}

// The lamp mask and light class added to a packed material that has none yet.
uvec4 with_light_bits(uvec4 material, int lamp_mask, int light_class) {
    uint bits = uint(lamp_mask & 0xFF) | (uint(light_class & 7) << 8);
    return uvec4(material.xyz, material.w | (bits << 16));
}

uvec4 pack_material(Surface s, int light_class) {
    uint lightmapped = s.has_lightmap ? 1u << 27 : 0u;  // bit 11 of the bits
    uvec4 material = uvec4(packUnorm2x16(s.base.rg), packUnorm2x16(vec2(s.base.b, 0.0)),
                           packHalf2x16(s.lightmap.rg),
                           (packHalf2x16(vec2(s.lightmap.b, 0.0)) & 0xFFFFu) | lightmapped);
    return with_light_bits(material, s.lamp_mask, light_class);
}

int packed_light_class(uvec4 material) {
    return int((material.w >> 24) & 7u);
}

Surface unpack_surface(vec4 world_ao, uvec4 normals, uvec4 material) {
    Surface s;
    s.world = world_ao.xyz;
    s.ao = world_ao.w;
    s.N = unpack_unit(normals.x);
    s.Ng = unpack_unit(normals.y);
    s.face = unpack_unit(normals.z);
    vec2 rm = unpackUnorm2x16(normals.w);
    s.roughness = rm.x;
    s.metallic = rm.y;
    s.base = vec3(unpackUnorm2x16(material.x), unpackUnorm2x16(material.y).x);
    s.lightmap = vec3(unpackHalf2x16(material.z), unpackHalf2x16(material.w).x);
    uint bits = material.w >> 16;
    s.lamp_mask = int(bits & 0xFFu);
    s.has_lightmap = (bits & (1u << 11)) != 0u;
    return s;
}

#endif  // FRAGMENT_SHADER
#endif  // GBUFFER_PACK_GLSL
