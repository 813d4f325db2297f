// The glass over the reflection: a second-surface (back-silvered) mirror. The output is the
// mirror's total reflectance per colour channel; the pass blends it as dst * src (ZERO,
// SRC_COLOR) over the reflected radiance already in the target. Drawn with depth func ALWAYS
// and depth writes on, it also puts the mirror's own depth back where the reflection was.
//
// Model (thin slab, incoherent sum of the bounces, no lateral ghost offset):
//   F   = Schlick(F0 = 0.04, mu)  front air->glass reflectance (n = 1.5: ((n-1)/(n+1))^2 = 0.04);
//         the glass->air interface at the refracted angle has the same reflectance (Stokes
//         reciprocity), so the inner bounces use F too.
//   T   = T0^(1 / mu_t)           internal transmittance of one pass through the glass, Beer-Lambert
//         with the path length thickness / mu_t, mu_t = cos of the refracted angle (Snell).
//   Rs  = silver's reflectance (its variation with angle is < 1% over mu_t in [0.745, 1]).
//   R   = F + (1-F)^2 Rs T^2 / (1 - F Rs T^2)   (geometric series of the internal bounces).
// At normal incidence R ~ 0.94 in green; at grazing incidence F -> 1 and R -> 1.
#include "world_position.glsl"

#ifdef FRAGMENT_SHADER
in vec3 v_world;
uniform vec3 u_camera_pos;
uniform vec3 u_normal;        // the mirror plane's unit normal, toward the room
uniform vec3 u_silver;        // silver's normal-incidence reflectance, linear rgb
uniform vec3 u_glass_t0;      // glass internal transmittance, one pass at normal incidence
uniform float u_glass_f0;     // front-surface Fresnel F0
uniform float u_glass_ior;
layout(location = 0) out vec4 out_color;

void main() {
    vec3 V = u_camera_pos - v_world;
    float mu = clamp(abs(dot(normalize(V), u_normal)), 0.0, 1.0);
    // Schlick (1994) on the air->glass interface.
    float F = u_glass_f0 + (1.0 - u_glass_f0) * pow(1.0 - mu, 5.0);
    // Snell: sin(theta_t) = sin(theta_i) / n.
    float mu_t = sqrt(max(1.0 - (1.0 - mu * mu) / (u_glass_ior * u_glass_ior), 0.0));
    vec3 T = pow(u_glass_t0, vec3(1.0 / max(mu_t, 1e-3)));
    vec3 back = u_silver * T * T;
    vec3 R = F + (1.0 - F) * (1.0 - F) * back / (1.0 - F * back);
    out_color = vec4(R, 1.0);
}
#endif
