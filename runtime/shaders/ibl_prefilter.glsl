// GGX prefiltered specular cube map (split sum, Karis 2013), bake-time compute passes.
//
// With n = v = r (Karis' isotropic assumption) the prefiltered radiance of direction n is
//   P(n) = Int L(l) D(h) (n.l)+ dl / Int D(h) (n.l)+ dl,   h = normalize(n + l).
// Two passes, one per define:
//   IBL_FILTER       filtered importance sampling (Krivanek & Colbert 2008) of the source's
//                    mip chain with importance samples of D, l in n's tangent frame and the
//                    source lod of each (the same for every texel, since v = n everywhere:
//                    made once per mip by bake/ibl/prefilter.py ggx_samples);
//   IBL_BRUTE        exact sum of the integral over every texel of a small source mip, with
//                    texel solid angles (used where texels x source texels is small).
#include "brdf.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

// GL cube face direction for face coordinates a = 2s-1, b = 2t-1 (GL 4.5 table 8.19 inverted);
// the same as bake/ibl/cubemap.py face_uv_to_dir.
vec3 cube_dir(int face, float a, float b) {
    if (face == 0) return vec3(1.0, -b, -a);
    if (face == 1) return vec3(-1.0, -b, a);
    if (face == 2) return vec3(a, 1.0, b);
    if (face == 3) return vec3(a, -1.0, -b);
    if (face == 4) return vec3(a, -b, 1.0);
    return vec3(-a, -b, -1.0);
}

#if defined(IBL_FILTER)

uniform samplerCube source;
uniform int fine_count;  // samples[0, fine_count) read level 0 wherever they land
uniform int sample_count;
uniform int size;  // output face size
uniform float max_lod;

// The generated samples with l.z > 0, sorted by lod, read as a uniform block (llvmpipe
// reads those 2-3x faster than a storage buffer); their n.l weights sum to weight_sum.
layout(std140, binding = 0) uniform Samples { vec4 samples[MAX_SAMPLES]; };
uniform float weight_sum;
layout(rgba32f, binding = 0) uniform writeonly image2DArray target;

void main() {
    ivec3 p = ivec3(gl_GlobalInvocationID);
    if (p.x >= size || p.y >= size) return;
    vec2 ab = (vec2(p.xy) + 0.5) / float(size) * 2.0 - 1.0;
    vec3 n = normalize(cube_dir(p.z, ab.x, ab.y));
    vec3 up = abs(n.y) < 0.999 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    vec3 t = normalize(cross(up, n));
    vec3 b = cross(n, t);
    vec3 sum = vec3(0.0);
    // Samples narrower than a texel anywhere on the cube: a constant lod lets llvmpipe take
    // its single-level bilinear path, twice as fast as trilinear.
    for (int i = 0; i < fine_count; ++i) {
        vec4 s = samples[i];
        sum += textureLod(source, t * s.x + b * s.y + n * s.z, 0.0).rgb * s.z;
    }
    for (int i = fine_count; i < sample_count; ++i) {
        vec4 s = samples[i];
        vec3 l = t * s.x + b * s.y + n * s.z;
        // A texel at face coordinates (a, b) subtends (4/n^2) / (1 + a^2 + b^2)^(3/2), and
        // 1 + a^2 + b^2 = 1 / ma^2 for a unit l with major-axis component ma.
        vec3 al = abs(l);
        float ma = max(al.x, max(al.y, al.z));
        float lod = clamp(s.w - 1.5 * log2(ma), 0.0, max_lod);
        sum += textureLod(source, l, lod).rgb * s.z;  // weight n.l (Karis 2013)
    }
    imageStore(target, p, vec4(sum / weight_sum, 1.0));
}

#elif defined(IBL_BRUTE)

uniform int size;  // output face size
uniform bool accumulate;  // add to what earlier dispatches stored
uniform float perceptual_roughness;

// One block of source texels per dispatch: (direction, 0) and (solid angle * L, solid angle);
// padding texels have solid angle 0. Blocks keep each loop under llvmpipe's cap of 65535
// iterations, and a uniform block is read 2-3x faster than a storage buffer there.
layout(std140, binding = 1) uniform Source { vec4 texels[2 * BLOCK_TEXELS]; };
// Unnormalised (sum of w L, sum of w); the caller divides once every block has been added.
layout(rgba32f, binding = 0) uniform image2DArray target;

void main() {
    ivec3 p = ivec3(gl_GlobalInvocationID);
    if (p.x >= size || p.y >= size) return;
    vec2 ab = (vec2(p.xy) + 0.5) / float(size) * 2.0 - 1.0;
    vec3 n = normalize(cube_dir(p.z, ab.x, ab.y));
    float alpha = brdf_alpha(perceptual_roughness);
    vec4 acc = vec4(0.0);
    for (int i = 0; i < BLOCK_TEXELS; ++i) {
        float nl = dot(n, texels[2 * i].xyz);
        // n = v, so n.h = (1 + n.l) / |n + l| = sqrt((1 + n.l) / 2); the weight is D (n.l)+.
        acc += texels[2 * i + 1] * (D_GGX(sqrt(0.5 + 0.5 * nl), alpha) * max(nl, 0.0));
    }
    if (accumulate) acc += imageLoad(target, p);
    imageStore(target, p, acc);
}

#endif
