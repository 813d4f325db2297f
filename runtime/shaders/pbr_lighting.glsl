// The light a glTF metallic-roughness surface reflects toward the camera: the sun
// (directional), up to 8 punctual lamps, image-based light or a constant ambient. Written once
// for both ways the PBR pass shades (runtime/passes/pbr.py): forward, per fragment of each
// primitive (pbr.glsl), and deferred, once a pixel from the G-buffer (pbr_deferred.glsl).
// Output: linear scene-referred radiance (tone mapping is the post pass).
#ifndef PBR_LIGHTING_GLSL
#define PBR_LIGHTING_GLSL
#include "brdf.glsl"
#include "shadow.glsl"
#include "lamp_shadow.glsl"
#include "ibl.glsl"
#ifdef FRAGMENT_SHADER

// What the lighting needs of a surface point; pbr.glsl fills it from a primitive's material.
struct Surface {
    vec3 world;        // position, metres
    vec3 N;            // shading normal (normal-mapped), facing the viewer
    vec3 Ng;           // interpolated geometric normal, facing the viewer
    vec3 face;         // the triangle's plane normal, unnormalized (the sun's receiver plane)
    vec3 base;         // linear base colour
    float metallic;
    float roughness;   // perceptual, clamped
    float ao;
    bool has_lightmap;
    vec3 lightmap;     // E / pi of the indirect diffuse light, where has_lightmap
    int lamp_mask;     // bit i: lamp i can reach the primitive's box (runtime/culling.py)
};

uniform vec3 u_camera_pos;
uniform vec3 u_sun_dir;          // toward the sun
uniform vec3 u_sun_irradiance;   // W/m^2 on a plane facing the sun

const int MAX_LAMPS = 8;
uniform int u_lamp_count;
uniform vec3 u_lamp_pos[MAX_LAMPS];
uniform vec3 u_lamp_intensity[MAX_LAMPS];  // W/sr, colour included
uniform vec3 u_lamp_dir[MAX_LAMPS];        // direction a spot points; zero for point lamps
uniform vec2 u_lamp_cone[MAX_LAMPS];       // (cos outer, cos inner)

uniform vec3 u_ambient;          // constant ambient radiance (used when IBL is off)

// Image-based lighting (runtime/environment.py): the sky everywhere, a probe inside its box.
const int MAX_PROBES = 2;
uniform bool u_ibl;
uniform sampler2D u_brdf_lut;
uniform vec3 u_sky_sh[9];
// Prefiltered specular light (runtime/environment.py): probe i in layer i, the sky in layer
// MAX_PROBES (a slot without a probe repeats it), all with the same levels.
uniform samplerCubeArray u_specular;
uniform float u_specular_levels;
uniform int u_specular_layers;       // MAX_PROBES + 1; a uniform, so the loop stays a loop
uniform int u_probe_count;
uniform vec3 u_probe_sh[9 * MAX_PROBES];
uniform vec3 u_probe_pos[MAX_PROBES];
uniform vec3 u_probe_min[MAX_PROBES];
uniform vec3 u_probe_max[MAX_PROBES];
uniform float u_probe_margin;        // metres over which a probe's influence fades outside its box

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

// Weights of the probes at p, in order of precedence, each taking its influence of what the
// ones before it left (the first probe whose box holds the point takes all of it); returns
// what is left for the sky. Constant loop bounds: the compiler unrolls them, so the uniform
// arrays are indexed by constants (llvmpipe gathers per pixel otherwise).
float probe_weights(vec3 p, out float w[MAX_PROBES]) {
    float left = 1.0;
    for (int i = 0; i < MAX_PROBES; ++i) {
        w[i] = i < u_probe_count ? left * probe_influence(p, i) : 0.0;
        left -= w[i];
    }
    return left;
}

// The probes' and the sky's prefiltered light along R at p, blended by their weights (w, then
// the sky's). A loop over the array's layers that ends after the last layer the pixel weighs:
// a software rasterizer runs both sides of every branch but leaves a loop once none of its
// pixels is in it, so inside the room probe's box a pixel pays for one lookup, not three (the
// probe arrays indexed by the loop's layer cost llvmpipe a gather each, far less).
vec3 prefiltered_light(vec3 p, vec3 R, float roughness, float w[MAX_PROBES], float sky) {
    float weight[MAX_PROBES + 1];
    int last = 0;
    for (int i = 0; i < MAX_PROBES; ++i) {
        weight[i] = w[i];
        if (w[i] > 0.0) last = i;
    }
    weight[MAX_PROBES] = sky;
    if (sky > 0.0) last = MAX_PROBES;
    vec3 light = vec3(0.0);
    for (int layer = 0; layer < u_specular_layers; ++layer) {
        if (weight[layer] > 0.0) {
            int i = min(layer, MAX_PROBES - 1);  // in bounds on the sky's layer too
            vec3 dir = layer < MAX_PROBES
                ? ibl_box_project(p, R, u_probe_pos[i], u_probe_min[i], u_probe_max[i]) : R;
            light += weight[layer]
                   * ibl_prefiltered_layer(u_specular, layer, dir, roughness, u_specular_levels);
        }
        if (layer >= last) break;
    }
    return light;
}

vec3 probe_irradiance(int i, vec3 N) {
    vec3 sh[9];
    for (int k = 0; k < 9; ++k) sh[k] = u_probe_sh[9 * i + k];
    return ibl_sh9_irradiance(sh, N);
}

// Split-sum IBL from the probes and the sky, blended by probe_weights. Light counted once: a
// lightmapped surface takes its diffuse indirect light from the lightmap alone (occlusion is
// in it), its specular from the probes; the rest take SH9 diffuse times ao too.
vec3 image_based_light(Surface s, vec3 V) {
    IblSurface surface = ibl_surface(s.N, V, s.base, s.metallic, s.roughness, s.ao, u_brdf_lut);
    vec3 R = ibl_dominant_direction(s.N, reflect(-V, s.N), s.roughness);
    float w[MAX_PROBES];
    float sky = probe_weights(s.world, w);
    vec3 prefiltered = prefiltered_light(s.world, R, s.roughness, w, sky);
    vec3 irradiance;
    if (s.has_lightmap) {
        irradiance = s.lightmap;
    } else {
        irradiance = vec3(0.0);
        for (int i = 0; i < MAX_PROBES; ++i)
            if (w[i] > 0.0) irradiance += w[i] * probe_irradiance(i, s.N);
        if (sky > 0.0) {
            vec3 sh[9];
            for (int k = 0; k < 9; ++k) sh[k] = u_sky_sh[k];
            irradiance += sky * ibl_sh9_irradiance(sh, s.N);
        }
        irradiance *= s.ao;
    }
    return ibl_shade(surface, prefiltered, irradiance);
}

// Reflected radiance of the sun, the lamps and the environment (emission is the caller's).
vec3 surface_radiance(Surface s) {
    vec3 V = normalize(u_camera_pos - s.world);
    vec3 Ls = normalize(u_sun_dir);
    float sun_visibility = sun_shadow(s.world, s.Ng, s.face, dot(s.Ng, Ls));  // the sun term only
    vec3 color = sun_visibility * brdf_direct(s.N, V, Ls, s.base, s.metallic, s.roughness,
                                              u_sun_irradiance);
    for (int i = 0; i < u_lamp_count; ++i) {
        if ((s.lamp_mask & (1 << i)) == 0) continue;  // uniform per draw when forward
        vec3 d = u_lamp_pos[i] - s.world;
        float dist2 = max(dot(d, d), 1e-4);
        vec3 L = d * inversesqrt(dist2);
        vec3 E = u_lamp_intensity[i] * spot_factor(i, L) / dist2;  // inverse-square law
        if (max(E.r, max(E.g, E.b)) <= 0.0 || dot(s.N, L) <= 0.0) continue;
        E *= lamp_visibility(i, u_lamp_pos[i], s.world, s.Ng);  // diffuse and specular alike
        color += brdf_direct(s.N, V, L, s.base, s.metallic, s.roughness, E);
    }
    if (u_ibl) {
        color += image_based_light(s, V);
    } else {
        vec3 c_diff = mix(s.base, vec3(0.0), s.metallic);
        color += u_ambient * c_diff * s.ao;
    }
    return color;
}

#endif  // FRAGMENT_SHADER
#endif  // PBR_LIGHTING_GLSL
