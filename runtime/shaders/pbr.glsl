// glTF primitives with their metallic-roughness materials. The vertex stage serves every
// draw of the PBR pass (runtime/passes/pbr.py); the fragment stage reads the material into a
// Surface (pbr_lighting.glsl) and either shades it here (forward) or, compiled with
// PBR_GBUFFER, writes it to the G-buffer (runtime/gbuffer.py) for pbr_deferred.glsl.
#include "pbr_lighting.glsl"
#include "gbuffer_pack.glsl"
#include "debug_channels.glsl"

#ifdef VERTEX_SHADER
layout(location = 0) in vec3 in_position;   // world space (the loader pre-transforms)
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec4 in_tangent;
layout(location = 3) in vec2 in_uv;
layout(location = 4) in vec2 in_lightmap_uv;  // TEXCOORD_1 (zeros where the glTF has none)

uniform mat4 u_view_proj;
uniform vec4 u_clip_plane;   // world plane; negative side is clipped (mirror pass)

out vec3 v_world;
out vec3 v_normal;
out vec4 v_tangent;
out vec2 v_uv;
out vec2 v_lightmap_uv;
invariant gl_Position;  // the depth pre-pass (depth_prepass.glsl) must meet the same depths

void main() {
    v_world = in_position;
    v_normal = in_normal;
    v_tangent = in_tangent;
    v_uv = in_uv;
    v_lightmap_uv = in_lightmap_uv;
    gl_ClipDistance[0] = dot(vec4(in_position, 1.0), u_clip_plane);
    gl_Position = u_view_proj * vec4(in_position, 1.0);
}
#endif

#ifdef FRAGMENT_SHADER
in vec3 v_world;
in vec3 v_normal;
in vec4 v_tangent;
in vec2 v_uv;
in vec2 v_lightmap_uv;

uniform int u_lamp_mask;  // bit i: lamp i can reach this draw's box (runtime/culling.py)

uniform vec4 u_base_color;
uniform float u_metallic;
uniform float u_roughness;
uniform float u_normal_scale;
uniform float u_occlusion_strength;
uniform vec3 u_emissive;         // glTF emissiveFactor times KHR_materials_emissive_strength
uniform bool u_has_tangents;

uniform sampler2D base_color_tex;
uniform sampler2D metal_rough_tex;   // glTF: G = roughness, B = metallic
uniform sampler2D normal_tex;
uniform sampler2D occlusion_tex;     // glTF: R = occlusion (the same ARM image)
uniform sampler2D emissive_tex;      // sRGB, decoded on upload; white when absent
// Lightmap (runtime/lightmap.py): E / pi of all diffuse light but direct sun and lamps. Where
// a surface has one it replaces the probes' SH9 diffuse; the probes keep the specular part.
uniform bool u_has_lightmap;
uniform sampler2D lightmap_tex;

vec3 shading_normal() {
    vec3 N = normalize(v_normal);
    if (!gl_FrontFacing) N = -N;  // double-sided: light the side we see
    if (u_has_tangents) {
        vec3 T = normalize(v_tangent.xyz - N * dot(N, v_tangent.xyz));
        vec3 B = cross(N, T) * v_tangent.w * (gl_FrontFacing ? 1.0 : -1.0);
        vec3 t = texture(normal_tex, v_uv).xyz * 2.0 - 1.0;
        t.xy *= u_normal_scale;
        N = normalize(mat3(T, B, N) * t);
    }
    return N;
}

// The fragment's surface: this draw's material and lightmap at the interpolated attributes,
// its lamp bits not yet set (lit_by_lamps).
Surface fragment_surface() {
    Surface s;
    s.world = v_world;
    s.face = shadow_face_normal(v_world);  // derivatives first, in uniform control flow
    vec4 base = u_base_color * texture(base_color_tex, v_uv);
    vec3 mr = texture(metal_rough_tex, v_uv).rgb;
    s.base = base.rgb;
    s.roughness = clamp(u_roughness * mr.g, 0.02, 1.0);
    s.metallic = clamp(u_metallic * mr.b, 0.0, 1.0);
#ifdef MATERIAL_ARM
    float occlusion = mr.r;  // one ARM image holds occlusion too (the bake packs them)
#else
    float occlusion = texture(occlusion_tex, v_uv).r;
#endif
    s.ao = 1.0 + u_occlusion_strength * (occlusion - 1.0);
    s.N = shading_normal();
    s.Ng = normalize(v_normal);
    if (!gl_FrontFacing) s.Ng = -s.Ng;
    s.has_lightmap = u_has_lightmap;  // uniform per draw
    s.lightmap = u_has_lightmap ? texture(lightmap_tex, v_lightmap_uv).rgb : vec3(0.0);
    s.lamp_mask = 0;
    return s;
}

// The surface with its lamp bits: the draw's lamps that light it.
Surface lit_by_lamps(Surface s) {
    s.lamp_mask = lamps_lighting(u_lamp_mask, s.world, s.N);
    return s;
}

// Emitted radiance, W/(m^2 sr); a uniform branch: most materials emit nothing.
vec3 fragment_emission() {
    return u_emissive != vec3(0.0) ? u_emissive * texture(emissive_tex, v_uv).rgb : vec3(0.0);
}

#ifdef PBR_GBUFFER
// runtime/gbuffer.py LAYOUT, packed by gbuffer_pack.glsl. An emissive material's program
// (MATERIAL_EMISSIVE) also writes its emission straight to the HDR target, which
// pbr_deferred.glsl then adds the reflected light to; the others leave the frame's clear
// there (no emission) and save the pass a target (runtime/passes/pbr.py material variants).
#ifdef MATERIAL_EMISSIVE
layout(location = 0) out vec4 out_emission;
const int FIRST_SURFACE_OUTPUT = 1;
#else
const int FIRST_SURFACE_OUTPUT = 0;
#endif
layout(location = FIRST_SURFACE_OUTPUT) out vec4 out_world_ao;
layout(location = FIRST_SURFACE_OUTPUT + 1) out uvec4 out_normals;
layout(location = FIRST_SURFACE_OUTPUT + 2) out uvec4 out_material;

void main() {
    Surface s = fragment_surface();  // no lamp bits yet: packed as 0
#ifdef MATERIAL_EMISSIVE
    out_emission = vec4(fragment_emission(), 1.0);
#endif
    out_world_ao = vec4(s.world, s.ao);
    out_normals = pack_normals(s);
    uvec4 material = pack_material(s, 0);
    // Lamp bits and class (pbr_deferred.glsl) from the values the lighting pass will unpack.
    Surface stored = lit_by_lamps(unpack_surface(out_world_ao, out_normals, material));
    out_material = with_light_bits(material, stored.lamp_mask, light_class(stored));
}
#else
layout(location = 0) out vec4 out_color;

void main() {
    Surface s = lit_by_lamps(fragment_surface());
    if (u_debug_channel != 0) {
        out_color = vec4(debug_channel(s.base, s.N, s.roughness, s.metallic, s.ao, s.lightmap),
                         1.0);
        return;
    }
    out_color = vec4(surface_radiance(s) + fragment_emission(), 1.0);
}
#endif
#endif
