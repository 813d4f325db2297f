// Image-based lighting lookups for the PBR shader: SH9 diffuse, split-sum specular.
// Conventions (bake/ibl/sh9.py, bake/ibl/prefilter.py, bake/ibl/brdf_lut.py):
// - SH9: real orthonormal SH, bands 0-2, index l(l+1)+m, of the world direction (x, y, z);
//   the coefficients passed in are sh9.json's "irradiance" ones, already (A_l / pi) L_lm, so
//   the sum is E / pi: multiply by the diffuse albedo to get outgoing radiance.
// - Prefiltered specular: mip m holds perceptual roughness m / (levels - 1).
// - BRDF LUT: u = N.V, v = perceptual roughness, RG = (A, B), specular albedo F0 * A + B.
#ifndef IBL_GLSL
#define IBL_GLSL

#include "brdf.glsl"

// Irradiance over pi from SH9 (Ramamoorthi & Hanrahan 2001, eq. 13 with the band factors
// folded into the coefficients). Clamped at 0: band-limited SH can ring below zero.
vec3 ibl_sh9_irradiance(vec3 sh[9], vec3 n) {
    vec3 e = sh[0] * 0.282095
           + sh[1] * (0.488603 * n.y) + sh[2] * (0.488603 * n.z) + sh[3] * (0.488603 * n.x)
           + sh[4] * (1.092548 * n.x * n.y) + sh[5] * (1.092548 * n.y * n.z)
           + sh[6] * (0.315392 * (3.0 * n.z * n.z - 1.0)) + sh[7] * (1.092548 * n.x * n.z)
           + sh[8] * (0.546274 * (n.x * n.x - n.y * n.y));
    return max(e, vec3(0.0));
}

// The mip level that holds a perceptual roughness: roughness * (levels - 1).
float ibl_specular_lod(float roughness, float levels) {
    return clamp(roughness, 0.0, 1.0) * (levels - 1.0);
}

// Prefiltered radiance along r for a perceptual roughness.
vec3 ibl_prefiltered(samplerCube specular, vec3 r, float roughness, float levels) {
    return textureLod(specular, r, ibl_specular_lod(roughness, levels)).rgb;
}

// The same from one layer of a cube-map array (runtime/cube_array.py).
vec3 ibl_prefiltered_layer(samplerCubeArray specular, int layer, vec3 r, float roughness,
                           float levels) {
    return textureLod(specular, vec4(r, float(layer)), ibl_specular_lod(roughness, levels)).rgb;
}

// Split-sum BRDF terms (A, B) at (N.V, roughness); texel centres are at (i + 0.5) / size,
// so the plain texture coordinate is right.
vec2 ibl_brdf_lut(sampler2D lut, float NdotV, float roughness) {
    return texture(lut, vec2(clamp(NdotV, 0.0, 1.0), clamp(roughness, 0.0, 1.0))).rg;
}

// Specular occlusion from ambient occlusion (Lagarde & de Rousiers 2014, "Moving Frostbite to
// PBR", listing 26): open AO cones close faster for smooth, grazing reflections.
float ibl_specular_occlusion(float NdotV, float ao, float roughness) {
    float alpha = brdf_alpha(roughness);
    return clamp(pow(NdotV + ao, exp2(-16.0 * alpha - 1.0)) - 1.0 + ao, 0.0, 1.0);
}

// Direction of the GGX lobe's peak for a rough surface (Lagarde & de Rousiers 2014, listing
// 22): leans from the mirror direction r toward the normal n as roughness grows.
vec3 ibl_dominant_direction(vec3 n, vec3 r, float roughness) {
    float a = brdf_alpha(roughness);
    return normalize(mix(n, r, (1.0 - a) * (sqrt(1.0 - a) + a)));
}

// Parallax-corrected reflection for a local probe (Lagarde & Zanuttini 2012, "Local
// image-based lighting with parallax-corrected cubemap"): intersect the ray pos + t r with
// the probe's influence box from inside and look up the cube along (hit - probe centre).
// Outside the box the plain direction r is returned.
vec3 ibl_box_project(vec3 pos, vec3 r, vec3 probe_pos, vec3 box_min, vec3 box_max) {
    if (any(lessThan(pos, box_min)) || any(greaterThan(pos, box_max))) return r;
    vec3 inv = 1.0 / r;  // +-inf on an axis the ray is parallel to: that plane never hits
    vec3 far_t = max((box_max - pos) * inv, (box_min - pos) * inv);
    float t = min(min(far_t.x, far_t.y), far_t.z);
    return pos + r * t - probe_pos;
}

// Diffuse albedo under image-based (or baked) light: Lambert scaled by 1 - (F0 A + B), the
// energy the specular lobe did not reflect (a single-scattering approximation).
vec3 ibl_diffuse_albedo(vec3 base_color, float metallic, vec3 spec_albedo) {
    return (1.0 - spec_albedo) * (1.0 - metallic) * base_color;
}

// The split-sum factors of a glTF metallic-roughness surface that no probe changes: its
// specular albedo F0 A + B (Karis 2013: the split sum's second factor), the specular occlusion
// from ao, and the diffuse albedo. Computed once a pixel; the light they multiply is blended
// over the probes and the sky (pbr.glsl), which is the same sum as blending whole shaded
// results, since shading is linear in light.
struct IblSurface {
    vec3 spec_albedo;
    float spec_occlusion;
    vec3 diffuse_albedo;
};

IblSurface ibl_surface(vec3 n, vec3 v, vec3 base_color, float metallic, float roughness,
                       float ao, sampler2D lut) {
    float NdotV = clamp(dot(n, v), 1e-4, 1.0);
    vec3 f0 = mix(vec3(0.04), base_color, metallic);
    vec2 ab = ibl_brdf_lut(lut, NdotV, roughness);
    IblSurface s;
    s.spec_albedo = f0 * ab.x + ab.y;
    s.spec_occlusion = ibl_specular_occlusion(NdotV, ao, roughness);
    s.diffuse_albedo = ibl_diffuse_albedo(base_color, metallic, s.spec_albedo);
    return s;
}

// Outgoing radiance of that surface under prefiltered radiance `prefiltered` along its
// reflection and diffuse light `irradiance` (E / pi, occlusion already applied).
vec3 ibl_shade(IblSurface s, vec3 prefiltered, vec3 irradiance) {
    return s.diffuse_albedo * irradiance + prefiltered * s.spec_albedo * s.spec_occlusion;
}

#ifdef IBL_EVAL_KERNEL
// A compute entry point that evaluates the lookups above for a list of inputs, so that tests
// can compare them with numpy (tests/bake/test_sh9.py, test_cubemap.py, test_brdf_lut.py).
// Input i is two vec4: (direction, roughness) and (position, N.V); output i is four vec4:
// SH9 irradiance, prefiltered radiance, box-projected direction, (A, B, spec. occlusion, 0).
layout(local_size_x = 64) in;
uniform int u_count;
uniform vec3 u_sh9[9];
uniform samplerCube u_specular;
uniform float u_levels;
uniform sampler2D u_lut;
uniform float u_ao;
uniform vec3 u_probe_pos;
uniform vec3 u_box_min;
uniform vec3 u_box_max;
layout(std430, binding = 0) readonly buffer EvalIn { vec4 eval_in[]; };
layout(std430, binding = 1) writeonly buffer EvalOut { vec4 eval_out[]; };

void main() {
    int i = int(gl_GlobalInvocationID.x);
    if (i >= u_count) return;
    vec3 d = eval_in[2 * i].xyz;
    float roughness = eval_in[2 * i].w;
    vec3 pos = eval_in[2 * i + 1].xyz;
    float NdotV = eval_in[2 * i + 1].w;
    eval_out[4 * i] = vec4(ibl_sh9_irradiance(u_sh9, d), 0.0);
    eval_out[4 * i + 1] = vec4(ibl_prefiltered(u_specular, d, roughness, u_levels), 0.0);
    eval_out[4 * i + 2] = vec4(ibl_box_project(pos, d, u_probe_pos, u_box_min, u_box_max), 0.0);
    eval_out[4 * i + 3] = vec4(ibl_brdf_lut(u_lut, NdotV, roughness),
                               ibl_specular_occlusion(NdotV, u_ao, roughness), 0.0);
}
#endif

#endif
