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

// Light classes (pbr_deferred.glsl): which terms a pixel's light needs, and so which a program
// compiled for one class evaluates; runtime/passes/pbr.py has the same bits. A program without
// LIGHT_CLASS evaluates every term, each where a pixel needs it.
const int LIGHT_SUN = 1;     // the surface faces the sun (its shading and geometric normals)
const int LIGHT_LAMPS = 2;   // some lamp lights the pixel (Surface.lamp_mask != 0)
const int LIGHT_SH9 = 4;     // no lightmap: diffuse from the probes' and the sky's SH9
#ifdef LIGHT_CLASS
const int light_terms = LIGHT_CLASS;
#else
const int light_terms = LIGHT_SUN | LIGHT_LAMPS | LIGHT_SH9;
#endif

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
    int lamp_mask;     // bit i: lamp i lights this point (lamps_lighting)
};

uniform vec3 u_camera_pos;
uniform vec3 u_sun_dir;          // toward the sun
uniform vec3 u_sun_irradiance;   // W/m^2 on a plane facing the sun

const int MAX_LAMPS = 8;
// The scene's lamp count, a compile-time constant (runtime/passes/pbr.py compiles the programs
// for the loaded scene): loops over the lamps unroll and index the arrays by constants, which
// a software rasterizer would otherwise gather lane by lane.
#ifndef LAMP_COUNT
#error "LAMP_COUNT must be defined: the number of lamps the program is compiled for"
#endif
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

// One lamp's uniforms (its shadow cube's too, lamp_shadow.glsl).
struct Lamp {
    vec3 pos;
    vec3 intensity;
    vec3 dir;
    vec2 cone;
    int layer;
    float radius;
};

// Lamp i for a constant i: plain uniform loads.
Lamp lamp_uniforms(int i) {
    return Lamp(u_lamp_pos[i], u_lamp_intensity[i], u_lamp_dir[i], u_lamp_cone[i],
                u_lamp_layer[i], u_lamp_radius[i]);
}

// Lamp i for an i that differs from pixel to pixel: a select over the constant indices (the
// loop unrolls), which costs a software rasterizer less than indexing each array by i.
Lamp lamp_at(int i) {
    Lamp lamp = lamp_uniforms(0);
    for (int k = 1; k < LAMP_COUNT; ++k) {
        if (i == k) lamp = lamp_uniforms(k);
    }
    return lamp;
}

// KHR_lights_punctual spot falloff, the extension's reference code: a linear ramp in the cosine
// from the outer to the inner cone, squared (steep near the inner cone, levelling off outside).
float spot_factor(Lamp lamp, vec3 L) {
    if (dot(lamp.dir, lamp.dir) == 0.0) return 1.0;
    float cd = dot(lamp.dir, -L);
    float ramp = (cd - lamp.cone.x) / max(0.001, lamp.cone.y - lamp.cone.x);
    ramp = clamp(ramp, 0.0, 1.0);
    return ramp * ramp;
}

// Irradiance (W/m^2 on a plane facing the lamp) a lamp sends to a point with shading normal N,
// before its shadow, and the direction L toward it: zero where N faces away from the lamp or
// the point lies outside a spot's cone, where the lamp adds nothing.
vec3 lamp_irradiance(Lamp lamp, vec3 world, vec3 N, out vec3 L) {
    vec3 d = lamp.pos - world;
    float dist2 = max(dot(d, d), 1e-4);
    L = d * inversesqrt(dist2);
    vec3 E = lamp.intensity * spot_factor(lamp, L) / dist2;  // inverse-square law
    return max(E.r, max(E.g, E.b)) > 0.0 && dot(N, L) > 0.0 ? E : vec3(0.0);
}

// The bits of `mask` (the lamps that can reach the draw's box) whose lamp lights this point at
// all: the lamps surface_radiance loops over.
int lamps_lighting(int mask, vec3 world, vec3 N) {
    int bits = 0;
    for (int i = 0; i < LAMP_COUNT; ++i) {
        vec3 L;
        if ((mask & (1 << i)) != 0 && lamp_irradiance(lamp_uniforms(i), world, N, L) != vec3(0.0))
            bits |= 1 << i;
    }
    return bits;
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
    vec3 irradiance = s.lightmap;
    if ((light_terms & LIGHT_SH9) != 0 && !s.has_lightmap) {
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

// The class of a surface point: the terms surface_radiance needs there (a program compiled for
// it leaves the others out and gives the same light). Cheap tests only, since the G-buffer
// pass runs them at every fragment it writes; each term's own early-outs do the rest.
int light_class(Surface s) {
    int terms = 0;
    vec3 Ls = normalize(u_sun_dir);
    // Else brdf_direct (NdotL of N) gives 0, or sun_shadow does (NdotL of Ng) when it filters:
    // with shadows off it is 1 there, and a normal map can turn N toward the sun.
    bool faces_sun = dot(s.Ng, Ls) > 0.0 || sun_shadow_mode() == 0;
    bool sun = u_sun_irradiance != vec3(0.0) && dot(s.N, Ls) > 0.0 && faces_sun;
    if (sun) terms |= LIGHT_SUN;
    if (s.lamp_mask != 0) terms |= LIGHT_LAMPS;
    if (u_ibl && !s.has_lightmap) terms |= LIGHT_SH9;
    return terms;
}

// Reflected radiance of the sun, the lamps and the environment (emission is the caller's).
vec3 surface_radiance(Surface s) {
    vec3 V = normalize(u_camera_pos - s.world);
    vec3 color = vec3(0.0);
    if ((light_terms & LIGHT_SUN) != 0) {
        vec3 Ls = normalize(u_sun_dir);
        float sun_visibility = sun_shadow(s.world, s.Ng, s.face, dot(s.Ng, Ls));  // the sun only
        color += sun_visibility * brdf_direct(s.N, V, Ls, s.base, s.metallic, s.roughness,
                                              u_sun_irradiance);
    }
    // Only the lamps this pixel's bits name (lamps_lighting): a loop that ends when no pixel
    // of the vector has a lamp left, where a loop over every lamp ran each lamp everywhere.
    int lamps = (light_terms & LIGHT_LAMPS) != 0 ? s.lamp_mask : 0;
    while (lamps != 0) {
        Lamp lamp = lamp_at(findLSB(lamps));
        lamps &= lamps - 1;
        vec3 L;
        vec3 E = lamp_irradiance(lamp, s.world, s.N, L);
        // Its shadow, diffuse and specular alike.
        E *= lamp_shadow_visibility(lamp.layer, lamp.radius, lamp.pos, s.world, s.Ng);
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
