// Metallic-roughness PBR for glTF primitives: the sun (directional), up to 8 punctual lamps,
// and an ambient term. Output: linear scene-referred radiance (tone mapping is the post pass).
#include "brdf.glsl"
#include "shadow.glsl"
#include "lamp_shadow.glsl"
#include "ibl.glsl"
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

uniform vec3 u_camera_pos;
uniform vec3 u_sun_dir;          // toward the sun
uniform vec3 u_sun_irradiance;   // W/m^2 on a plane facing the sun

const int MAX_LAMPS = 8;
uniform int u_lamp_count;
uniform vec3 u_lamp_pos[MAX_LAMPS];
uniform vec3 u_lamp_intensity[MAX_LAMPS];  // W/sr, colour included
uniform vec3 u_lamp_dir[MAX_LAMPS];        // direction a spot points; zero for point lamps
uniform vec2 u_lamp_cone[MAX_LAMPS];       // (cos outer, cos inner)
uniform int u_lamp_mask;  // bit i: lamp i can reach this draw's box (runtime/culling.py)

uniform vec4 u_base_color;
uniform float u_metallic;
uniform float u_roughness;
uniform float u_normal_scale;
uniform float u_occlusion_strength;
uniform vec3 u_emissive;         // glTF emissiveFactor times KHR_materials_emissive_strength
uniform bool u_has_tangents;
uniform vec3 u_ambient;          // constant ambient radiance (used when IBL is off)

// Image-based lighting (runtime/environment.py): the sky everywhere, a probe inside its box.
const int MAX_PROBES = 2;
uniform bool u_ibl;
uniform sampler2D u_brdf_lut;
uniform vec3 u_sky_sh[9];
uniform samplerCube u_sky_specular;
uniform float u_sky_levels;
uniform int u_probe_count;
uniform vec3 u_probe_sh[9 * MAX_PROBES];
uniform samplerCube u_probe_specular0;
uniform samplerCube u_probe_specular1;
uniform float u_probe_levels[MAX_PROBES];
uniform vec3 u_probe_pos[MAX_PROBES];
uniform vec3 u_probe_min[MAX_PROBES];
uniform vec3 u_probe_max[MAX_PROBES];
uniform float u_probe_margin;        // metres over which a probe's influence fades outside its box

uniform sampler2D base_color_tex;
uniform sampler2D metal_rough_tex;   // glTF: G = roughness, B = metallic
uniform sampler2D normal_tex;
uniform sampler2D occlusion_tex;     // glTF: R = occlusion (the same ARM image)
uniform sampler2D emissive_tex;      // sRGB, decoded on upload; white when absent
// Lightmap (runtime/lightmap.py): E / pi of all diffuse light but direct sun and lamps. Where
// a surface has one it replaces the probes' SH9 diffuse; the probes keep the specular part.
uniform bool u_has_lightmap;
uniform sampler2D lightmap_tex;

layout(location = 0) out vec4 out_color;

vec3 shading_normal(vec3 V) {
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

// KHR_lights_punctual spot falloff, the extension's reference code: a linear ramp in the cosine
// from the outer to the inner cone, squared (steep near the inner cone, levelling off outside).
float spot_factor(int i, vec3 L) {
    if (dot(u_lamp_dir[i], u_lamp_dir[i]) == 0.0) return 1.0;
    float cd = dot(u_lamp_dir[i], -L);
    float ramp = (cd - u_lamp_cone[i].x) / max(0.001, u_lamp_cone[i].y - u_lamp_cone[i].x);
    ramp = clamp(ramp, 0.0, 1.0);
    return ramp * ramp;
}

// Influence of probe i at p: 1 inside its box, falling smoothly to 0 at u_probe_margin metres
// outside it, so a wall on the box boundary never flips between probe and sky, and the gap
// between two adjacent boxes (the room and the terrace) is covered by both.
float probe_influence(vec3 p, int i) {
    vec3 outside = max(max(u_probe_min[i] - p, p - u_probe_max[i]), vec3(0.0));
    return 1.0 - smoothstep(0.0, u_probe_margin, length(outside));
}

// Weights of the probes at the point, in order of precedence, each taking its influence of
// what the ones before it left (the first probe whose box holds the point takes all of it);
// returns what is left for the sky. Constant loop bounds: the compiler unrolls them, so the
// uniform arrays are indexed by constants (llvmpipe gathers per pixel otherwise).
float probe_weights(out float w[MAX_PROBES]) {
    float left = 1.0;
    for (int i = 0; i < MAX_PROBES; ++i) {
        w[i] = i < u_probe_count ? left * probe_influence(v_world, i) : 0.0;
        left -= w[i];
    }
    return left;
}

vec3 probe_prefiltered(int i, vec3 R, float roughness) {
    vec3 dir = ibl_box_project(v_world, R, u_probe_pos[i], u_probe_min[i], u_probe_max[i]);
    if (i == 0) return ibl_prefiltered(u_probe_specular0, dir, roughness, u_probe_levels[0]);
    return ibl_prefiltered(u_probe_specular1, dir, roughness, u_probe_levels[1]);
}

vec3 probe_irradiance(int i, vec3 N) {
    vec3 sh[9];
    for (int k = 0; k < 9; ++k) sh[k] = u_probe_sh[9 * i + k];
    return ibl_sh9_irradiance(sh, N);
}

// Split-sum IBL from the probes and the sky, blended by probe_weights. Light counted once: a
// lightmapped surface takes its diffuse indirect light from the lightmap alone (occlusion is
// in it), its specular from the probes; the rest take SH9 diffuse times ao too.
vec3 image_based_light(vec3 N, vec3 V, vec3 base, float metallic, float roughness, float ao) {
    IblSurface surface = ibl_surface(N, V, base, metallic, roughness, ao, u_brdf_lut);
    vec3 R = ibl_dominant_direction(N, reflect(-V, N), roughness);
    float w[MAX_PROBES];
    float sky = probe_weights(w);
    vec3 prefiltered = vec3(0.0);
    for (int i = 0; i < MAX_PROBES; ++i)
        if (w[i] > 0.0) prefiltered += w[i] * probe_prefiltered(i, R, roughness);
    if (sky > 0.0)
        prefiltered += sky * ibl_prefiltered(u_sky_specular, R, roughness, u_sky_levels);
    vec3 irradiance;
    if (u_has_lightmap) {  // uniform per draw
        irradiance = texture(lightmap_tex, v_lightmap_uv).rgb;
    } else {
        irradiance = vec3(0.0);
        for (int i = 0; i < MAX_PROBES; ++i)
            if (w[i] > 0.0) irradiance += w[i] * probe_irradiance(i, N);
        if (sky > 0.0) {
            vec3 sh[9];
            for (int k = 0; k < 9; ++k) sh[k] = u_sky_sh[k];
            irradiance += sky * ibl_sh9_irradiance(sh, N);
        }
        irradiance *= ao;
    }
    return ibl_shade(surface, prefiltered, irradiance);
}

void main() {
    vec4 base = u_base_color * texture(base_color_tex, v_uv);
    vec3 mr = texture(metal_rough_tex, v_uv).rgb;
    float roughness = clamp(u_roughness * mr.g, 0.02, 1.0);
    float metallic = clamp(u_metallic * mr.b, 0.0, 1.0);
    float ao = 1.0 + u_occlusion_strength * (texture(occlusion_tex, v_uv).r - 1.0);

    vec3 V = normalize(u_camera_pos - v_world);
    vec3 N = shading_normal(V);
    if (u_debug_channel != 0) {
        vec3 lm = u_has_lightmap ? texture(lightmap_tex, v_lightmap_uv).rgb : vec3(0.0);
        out_color = vec4(debug_channel(base.rgb, N, roughness, metallic, ao, lm), 1.0);
        return;
    }

    vec3 Ng = normalize(v_normal);
    if (!gl_FrontFacing) Ng = -Ng;
    vec3 Ls = normalize(u_sun_dir);
    float sun_visibility = sun_shadow(v_world, Ng, dot(Ng, Ls));  // shadows the sun term only
    vec3 color = sun_visibility * brdf_direct(N, V, Ls, base.rgb, metallic, roughness,
                                              u_sun_irradiance);
    for (int i = 0; i < u_lamp_count; ++i) {
        if ((u_lamp_mask & (1 << i)) == 0) continue;  // uniform per draw: no divergence
        vec3 d = u_lamp_pos[i] - v_world;
        float dist2 = max(dot(d, d), 1e-4);
        vec3 L = d * inversesqrt(dist2);
        vec3 E = u_lamp_intensity[i] * spot_factor(i, L) / dist2;  // inverse-square law
        if (max(E.r, max(E.g, E.b)) <= 0.0 || dot(N, L) <= 0.0) continue;
        E *= lamp_visibility(i, u_lamp_pos[i], v_world, Ng);  // diffuse and specular alike
        color += brdf_direct(N, V, L, base.rgb, metallic, roughness, E);
    }
    if (u_ibl) {
        color += image_based_light(N, V, base.rgb, metallic, roughness, ao);
    } else {
        vec3 c_diff = mix(base.rgb, vec3(0.0), metallic);
        color += u_ambient * c_diff * ao;
    }
    if (u_emissive != vec3(0.0))  // uniform per draw: most materials emit nothing
        color += u_emissive * texture(emissive_tex, v_uv).rgb;  // radiance, W/(m^2 sr)
    out_color = vec4(color, 1.0);
}
#endif
