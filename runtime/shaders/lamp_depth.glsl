// Distance pass of the lamp shadow bake (bake/lamp_cubes.py): one face of a lamp's cube seen by
// a 90-degree perspective camera at the lamp. The R32F target receives the radial distance in
// metres from the lamp to the nearest surface (the quantity runtime/shaders/lamp_shadow.glsl
// compares), so the lookup needs no projection; the depth buffer only picks the nearest surface.
// Surfaces closer than the lamp's radius lie inside its emitting sphere (a stem through a bulb,
// a socket): they cannot hide the whole lamp, so they do not cast here.

#include "world_position.glsl"

#ifdef FRAGMENT_SHADER
in vec3 v_world;
uniform vec3 u_lamp_pos;
uniform float u_lamp_radius;
layout(location = 0) out float out_distance;

void main() {
    float d = distance(v_world, u_lamp_pos);
    if (d < u_lamp_radius) discard;
    out_distance = d;
}
#endif
