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
const vec3 LAMP_UMBRA_ANGLES = vec3(0.15, 0.25, LAMP_MAX_ANGLE);  // runtime/lamp_shadows.py

uniform sampler2DArray u_lamp_shadows;  // R32F radial distance (m), nearest; 6 layers a cube
uniform int u_lamp_layer[LAMP_SHADOW_MAX];           // first layer of lamp i's cube; -1: none
uniform float u_lamp_radius[LAMP_SHADOW_MAX];        // metres
uniform float u_lamp_texel_angle;                    // radians per cube texel (2 / size)
uniform vec2 u_lamp_poisson[LAMP_FILTER_TAPS];       // unit disk, centre first
// Per cell of each cube face (runtime/lamp_shadows.py cube_bounds), for a receiver whose
// direction lies in the cell: the least distance in any texel a search tap can read (x), and
// the greatest in any texel a filter tap can read at each of LAMP_UMBRA_ANGLES (yzw).
uniform bool u_lamp_bounds_on;
uniform sampler2DArray u_lamp_bounds;

// Distance (m) from the lamp to the first surface along direction r, from its cube's layers.
float lamp_distance(int first_layer, vec3 r) {
    vec3 c = cube_face_coord(r);
    return texture(u_lamp_shadows, vec3(c.xy, float(first_layer) + c.z)).r;
}

// The greatest distance a filter tap at up to `angle` can read, from the bounds b.
float lamp_farthest(vec4 b, float angle) {
    angle *= 1.001;  // above the rounding of the angle the filter computes
    return angle <= LAMP_UMBRA_ANGLES.x ? b.y : angle <= LAMP_UMBRA_ANGLES.y ? b.z : b.w;
}

// 0..1: how much of a lamp of radius R at lamp_pos, its cube from `layer` (-1: none), reaches
// `world` (geometric normal Ng facing the viewer).
float lamp_shadow_visibility(int layer, float R, vec3 lamp_pos, vec3 world, vec3 Ng) {
    if (layer < 0) return 1.0;
    float texel = distance(world, lamp_pos) * u_lamp_texel_angle;  // metres per texel here
    vec3 dir = world + Ng * (1.5 * texel) - lamp_pos;  // normal offset against acne
    float dr = length(dir);
    dir /= dr;
    float ref = dr - 2.0 * texel - 0.002;  // slope-free constant bias, a couple of texels
    vec3 helper = abs(dir.y) < 0.9 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    vec3 T = normalize(cross(helper, dir));
    vec3 B = cross(dir, T);
    vec4 b = vec4(0.0);
    if (u_lamp_bounds_on) {
        // Exact early-outs, the answers the taps below would give. Lit: every search tap reads
        // s >= ref, no blocker. Dark: the filter angle shrinks as the blockers' mean distance
        // grows, and they lie no nearer than b.x, so it is at most `widest`; when every texel
        // within that reads s <= far < ref, every filter tap is dark, and so is the search's
        // first tap, which then counts as a blocker (its |o| is within the cone at s <= far).
        vec3 c = cube_face_coord(dir);
        b = texture(u_lamp_bounds, vec3(c.xy, float(layer) + c.z));
        if (b.x >= ref) return 1.0;
        float widest = clamp(R * (1.0 / b.x - 1.0 / dr), u_lamp_texel_angle, LAMP_MAX_ANGLE);
        float far = lamp_farthest(b, widest);
        float first = length(u_lamp_poisson[0]) * LAMP_MAX_ANGLE * 1.001;
        float first_cone = R * (1.0 / far - 1.0 / dr) + u_lamp_texel_angle;
        if (far < ref && first <= widest && first <= first_cone) return 0.0;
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
    // The same umbra test at the angle the search found.
    if (u_lamp_bounds_on && lamp_farthest(b, angle) < ref) return 0.0;
    float lit = 0.0;
    for (int k = 0; k < LAMP_FILTER_TAPS; ++k) {
        vec2 o = rot * u_lamp_poisson[k] * angle;
        lit += step(ref, lamp_distance(layer, dir + T * o.x + B * o.y));
    }
    return lit / float(LAMP_FILTER_TAPS);
}

// The same for lamp i of the uniforms.
float lamp_visibility(int i, vec3 lamp_pos, vec3 world, vec3 Ng) {
    return lamp_shadow_visibility(u_lamp_layer[i], u_lamp_radius[i], lamp_pos, world, Ng);
}

#endif  // FRAGMENT_SHADER
#endif  // LAMP_SHADOW_GLSL
