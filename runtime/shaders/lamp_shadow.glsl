// Visibility of the static lamps from their baked distance cubes (bake/lamp_cubes.py), with
// percentage-closer soft shadows for a spherical lamp. Uniforms: runtime/lamp_shadows.py.
//
// PCSS (Fernando 2005) around a point light of radius R. Seen from the lamp, a receiver at
// distance d_r and a blocker at distance d_b < d_r on the way: the blocker hides part of the
// lamp's sphere only if its direction lies within R (d_r - d_b) / (d_b d_r) radians of the
// receiver's direction (similar triangles through the blocker), and that angle is also the
// penumbra's half-width seen from the lamp. The search covers up to LAMP_MAX_ANGLE; the mean
// distance of blockers inside their cone sets the filter angle.
#ifndef LAMP_SHADOW_GLSL
#define LAMP_SHADOW_GLSL
#include "shadow.glsl"
#include "cube_face.glsl"
#ifdef FRAGMENT_SHADER

const int LAMP_SHADOW_MAX = 8;          // runtime/scene.py MAX_LAMPS
const int LAMP_SEARCH_TAPS = 12;
const int LAMP_FILTER_TAPS = 16;
const float LAMP_MAX_ANGLE = 0.35;      // radians: caps the search and the filter

uniform sampler2DArray u_lamp_shadows;  // R32F radial distance (m), nearest; 6 layers a cube
uniform int u_lamp_layer[LAMP_SHADOW_MAX];           // first layer of lamp i's cube; -1: none
uniform float u_lamp_radius[LAMP_SHADOW_MAX];        // metres
uniform float u_lamp_texel_angle;                    // radians per cube texel (2 / size)
uniform vec2 u_lamp_poisson[LAMP_FILTER_TAPS];       // unit disk, centre first
// Per cell of each cube face (runtime/lamp_shadows.py cube_bounds), the (min, max) distance
// in any texel a search tap can read for a receiver whose direction lies in the cell.
uniform bool u_lamp_bounds_on;
uniform sampler2DArray u_lamp_bounds;

// Distance (m) from the lamp to the first surface along direction r, from its cube's layers.
float lamp_distance(int first_layer, vec3 r) {
    vec3 c = cube_face_coord(r);
    return texture(u_lamp_shadows, vec3(c.xy, float(first_layer) + c.z)).r;
}

// 0..1: how much of lamp i reaches `world` (geometric normal Ng facing the viewer).
float lamp_visibility(int i, vec3 lamp_pos, vec3 world, vec3 Ng) {
    int layer = u_lamp_layer[i];
    if (layer < 0) return 1.0;
    float texel = distance(world, lamp_pos) * u_lamp_texel_angle;  // metres per texel here
    vec3 dir = world + Ng * (1.5 * texel) - lamp_pos;  // normal offset against acne
    float dr = length(dir);
    dir /= dr;
    float ref = dr - 2.0 * texel - 0.002;  // slope-free constant bias, a couple of texels
    vec3 helper = abs(dir.y) < 0.9 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    vec3 T = normalize(cross(helper, dir));
    vec3 B = cross(dir, T);
    float R = u_lamp_radius[i];
    if (u_lamp_bounds_on) {
        // Exact early-outs, the answers the taps below would give: every tap reads s >= ref
        // (no blocker: lit), or every tap reads s <= max < ref inside its cone, whose test
        // R (1/s - 1/dr) + texel >= |o| holds for the largest |o| at the largest s (umbra).
        vec3 c = cube_face_coord(dir);
        vec2 b = texture(u_lamp_bounds, vec3(c.xy, float(layer) + c.z)).rg;
        if (b.x >= ref) return 1.0;
        float cone = R * (1.0 / b.y - 1.0 / dr) + u_lamp_texel_angle;
        if (b.y < ref && cone >= LAMP_MAX_ANGLE * 1.001) return 0.0;
    }
    mat2 rot = shadow_rotation();

    float blocker_sum = 0.0;
    float blockers = 0.0;
    for (int k = 0; k < LAMP_SEARCH_TAPS; ++k) {
        vec2 o = rot * u_lamp_poisson[k] * LAMP_MAX_ANGLE;
        float s = lamp_distance(layer, dir + T * o.x + B * o.y);
        if (s < ref && length(o) <= R * (dr - s) / (s * dr) + u_lamp_texel_angle) {
            blocker_sum += s;
            blockers += 1.0;
        }
    }
    if (blockers == 0.0) return 1.0;
    // Every search tap blocked: the umbra (the filter disk lies inside the search disk), so the
    // filter taps are skipped there, as PCSS implementations commonly do.
    if (blockers == float(LAMP_SEARCH_TAPS)) return 0.0;
    float db = blocker_sum / blockers;
    float angle = clamp(R * (dr - db) / (db * dr), u_lamp_texel_angle, LAMP_MAX_ANGLE);
    float lit = 0.0;
    for (int k = 0; k < LAMP_FILTER_TAPS; ++k) {
        vec2 o = rot * u_lamp_poisson[k] * angle;
        lit += step(ref, lamp_distance(layer, dir + T * o.x + B * o.y));
    }
    return lit / float(LAMP_FILTER_TAPS);
}

#endif  // FRAGMENT_SHADER
#endif  // LAMP_SHADOW_GLSL
