// Sun visibility from the baked orthographic depth map (bake/steps/shadow.py): PCF and PCSS.
// Uniforms are set by runtime/shadow_map.py. The map holds window depth d = NDC z * 0.5 + 0.5
// (linear along the light for an orthographic projection; 1.0 where no surface is).
//
// Acne and contacts. A tap compares the stored depth of a texel centre with the receiver's own
// depth *at that texel centre*: the receiver's face plane (from screen derivatives of the world
// position, exact for a triangle) is extrapolated in shadow-texture space, the receiver-plane
// depth bias of Isidoro 2006 ("Shadow Mapping: GPU-based Tips and Techniques", GDC). That
// removes the slope error of wide kernels, so the remaining biases stay small: a constant and a
// slope-scaled one along the ray, and a normal offset (Holbert 2011, "Normal Offset Shadows")
// scaled by sin(incidence), all in texels. Small biases keep contact shadows attached.
#ifndef SHADOW_GLSL
#define SHADOW_GLSL
#ifdef FRAGMENT_SHADER  // uses gl_FragCoord and screen derivatives

const int SHADOW_MAX_TAPS = 64;
const float SHADOW_MAX_SLOPE = 10.0;      // tan(84 deg): steeper receiver planes are clamped
const float SHADOW_PCSS_MIN_RADIUS = 0.5; // texels; the bilinear taps add about one more

uniform sampler2D u_shadow_map;           // R32F, clamp to edge
uniform mat4 u_shadow_matrix;             // world -> (u, v, d), each in [0, 1] inside the map
uniform mat3 u_shadow_plane_matrix;       // inverse transpose of u_shadow_matrix's 3x3 part
// The filter, 0 off, 1 PCF, 2 PCSS: a uniform, or a constant where a program is compiled for
// one (SUN_SHADOW_MODE: pbr_deferred.glsl's light classes), which leaves the others' code out.
#ifdef SUN_SHADOW_MODE
int sun_shadow_mode() { return SUN_SHADOW_MODE; }
#else
uniform int u_shadow_mode;
int sun_shadow_mode() { return u_shadow_mode; }
#endif
uniform int u_shadow_taps;                // Poisson taps, 1..SHADOW_MAX_TAPS
uniform vec2 u_shadow_poisson[SHADOW_MAX_TAPS];  // unit disk, any prefix well spread
uniform float u_shadow_texel;             // metres per texel (the larger side)
uniform vec2 u_shadow_extent;             // metres the map spans in u and v
uniform float u_shadow_depth_range;       // metres between d = 0 and d = 1
uniform vec3 u_shadow_bias;               // constant, slope-scaled, normal offset (texels)
uniform float u_shadow_pcf_radius;        // texels (of u_shadow_texel)
uniform float u_shadow_tan_half_angle;    // tan(sun angular diameter / 2)
uniform float u_shadow_max_radius;        // texels; caps PCSS search and filter
// Depth bounds (runtime/shadow_map.py depth_bounds): per tile of u_shadow_bounds_tile texels,
// (min, max) stored depth within a PCF kernel's reach (xy) and PCSS's largest (zw).
uniform bool u_shadow_bounds_on;
uniform sampler2D u_shadow_bounds;
uniform int u_shadow_bounds_tile;
// Depth planes (runtime/shadow_planes.py), a texel per bounds tile, PCF's reach then PCSS's side
// by side: the plane (c, gx, gy) fitted to the tile's depths, at its centre and per texel, and
// r: every depth within the reach of the tile is at least that plane plus r.
uniform sampler2D u_shadow_planes;

// Interleaved gradient noise (Jimenez 2014, "Next Generation Post Processing in Call of Duty:
// Advanced Warfare", SIGGRAPH course): per-pixel rotation of the kernel.
float shadow_ign(vec2 pixel) {
    return fract(52.9829189 * fract(dot(pixel, vec2(0.06711056, 0.00583715))));
}

// Receiver depth at each of the four texel centres a textureGather at `uv` returns, in gather
// order (x: (0,1), y: (1,1), z: (1,0), w: (0,0)); `f` gets the bilinear weights.
vec4 shadow_receiver(vec2 uv, vec3 s, vec2 grad, float bias, out vec2 f, out vec2 gather_uv) {
    vec2 size = vec2(textureSize(u_shadow_map, 0));
    vec2 t = uv * size - 0.5;
    vec2 base = floor(t);
    f = t - base;
    gather_uv = (base + 1.0) / size;
    float d00 = s.z + dot(grad, (base + 0.5) / size - s.xy) - bias;
    vec2 step_d = grad / size;
    return d00 + vec4(step_d.y, step_d.x + step_d.y, step_d.x, 0.0);
}

// Bilinearly weighted depth test of the 2x2 texels around uv: 1 lit, 0 occluded.
float shadow_tap(vec2 uv, vec3 s, vec2 grad, float bias) {
    vec2 f, guv;
    vec4 ref = shadow_receiver(uv, s, grad, bias, f, guv);
    vec4 lit = step(ref, textureGather(u_shadow_map, guv, 0));
    return mix(mix(lit.w, lit.z, f.x), mix(lit.x, lit.y, f.x), f.y);
}

mat2 shadow_rotation() {
    float a = 6.28318530718 * shadow_ign(gl_FragCoord.xy);
    float c = cos(a), s = sin(a);
    return mat2(c, s, -s, c);
}

// Mean visibility over a disk of `radius` metres (circular in the world even where texels are
// not square), each Poisson tap a bilinear 2x2 depth test.
float shadow_pcf(vec3 s, vec2 grad, float bias, float radius, mat2 rot) {
    vec2 scale = vec2(radius) / u_shadow_extent;
    int taps = clamp(u_shadow_taps, 1, SHADOW_MAX_TAPS);
    float lit = 0.0;
    for (int i = 0; i < taps; ++i) {
        lit += shadow_tap(s.xy + rot * u_shadow_poisson[i] * scale, s, grad, bias);
    }
    return lit / float(taps);
}

// PCSS (Fernando 2005, "Percentage-Closer Soft Shadows", SIGGRAPH sketch) for a directional
// light of angular diameter theta. Seen from the receiver the sun is a cone of half-angle
// theta/2: a blocker z metres in front of it (along the light) and r metres to the side
// covers part of the sun only if r <= z tan(theta/2), and a blocker edge z metres away casts a
// penumbra of half-width z tan(theta/2). The search disk covers the widest cone (a blocker on
// the near plane); only blockers inside the cone enter the mean, so that far blockers beside a
// contact do not widen its penumbra.
float shadow_pcss(vec3 s, vec2 grad, float bias, mat2 rot) {
    float t = u_shadow_tan_half_angle;
    float min_r = SHADOW_PCSS_MIN_RADIUS * u_shadow_texel;
    float max_r = u_shadow_max_radius * u_shadow_texel;
    float search = clamp(s.z * u_shadow_depth_range * t, u_shadow_texel, max_r);
    int taps = clamp(u_shadow_taps, 1, SHADOW_MAX_TAPS);
    vec2 size = vec2(textureSize(u_shadow_map, 0));
    float gap_sum = 0.0;
    float blockers = 0.0;
    for (int i = 0; i < taps; ++i) {
        vec2 f, guv;
        vec2 uv = s.xy + rot * u_shadow_poisson[i] * (search / u_shadow_extent);
        vec4 ref = shadow_receiver(uv, s, grad, bias, f, guv);
        vec4 gap = (ref + bias - textureGather(u_shadow_map, guv, 0)) * u_shadow_depth_range;
        // Lateral distance of each gathered texel centre (gather order) from the receiver.
        vec2 c00 = ((guv * size - 1.0) / size - s.xy) * u_shadow_extent;
        vec2 step_m = u_shadow_extent / size;
        vec4 r = vec4(length(c00 + vec2(0.0, step_m.y)), length(c00 + step_m),
                      length(c00 + vec2(step_m.x, 0.0)), length(c00));
        vec4 hit = vec4(greaterThan(gap, vec4(bias * u_shadow_depth_range)))
                 * vec4(lessThanEqual(r, gap * t + u_shadow_texel));
        gap_sum += dot(hit, gap);
        blockers += dot(hit, vec4(1.0));
    }
    if (blockers == 0.0) return 1.0;
    float radius = clamp(gap_sum / blockers * t, min_r, max_r);
    return shadow_pcf(s, grad, bias, radius, rot);
}

// The plane normal (unnormalized) of the triangle a fragment lies on, for sun_shadow: from
// screen derivatives, so call it in uniform control flow; a triangle's points span its plane.
vec3 shadow_face_normal(vec3 world_pos) {
    return cross(dFdx(world_pos), dFdy(world_pos));
}

// Visibility of the sun (0..1) at a world point with its geometric normal (facing the viewer),
// its triangle's shadow_face_normal and NdotL = dot(geometric_normal, toward the sun).
// Multiply the sun's direct term only.
float sun_shadow(vec3 world_pos, vec3 geometric_normal, vec3 face, float NdotL) {
    if (sun_shadow_mode() == 0) return 1.0;
    if (NdotL <= 0.0) return 0.0;  // the sun is behind the surface
    float cos_i = max(NdotL, 1e-3);
    float sin_i = sqrt(max(1.0 - cos_i * cos_i, 0.0));
    float tan_i = min(sin_i / cos_i, SHADOW_MAX_SLOPE);

    vec3 p = world_pos + geometric_normal * (u_shadow_bias.z * u_shadow_texel * sin_i);
    vec3 s = (u_shadow_matrix * vec4(p, 1.0)).xyz;
    if (any(lessThan(s, vec3(0.0))) || any(greaterThan(s, vec3(1.0)))) return 1.0;  // off the map

    // Receiver plane in (u, v, d): normal n_s = A^-T n, so dd = -(n_s.x du + n_s.y dv) / n_s.z.
    vec3 n = dot(face, face) > 0.0 ? normalize(face) : geometric_normal;
    if (dot(n, geometric_normal) < 0.0) n = -n;
    vec3 ns = u_shadow_plane_matrix * n;
    vec2 grad = vec2(0.0);
    if (ns.z < 0.0) {  // faces the light (d decreases toward the sun)
        vec2 size = vec2(textureSize(u_shadow_map, 0));
        grad = -ns.xy / ns.z;
        float max_step = SHADOW_MAX_SLOPE * u_shadow_texel / u_shadow_depth_range;
        vec2 per_texel = grad / size;
        float len = length(per_texel);
        if (len > max_step) grad *= max_step / len;
    }
    float bias = (u_shadow_bias.x + u_shadow_bias.y * tan_i) * u_shadow_texel
               / u_shadow_depth_range;
    if (u_shadow_bounds_on) {
        // Every tap compares a receiver depth within `spread` of s.z - bias (the receiver
        // plane over the kernel's reach) with a stored depth within the tile's bounds: all
        // lit when the farthest receiver is in front of the nearest depth (PCF and PCSS: no
        // blocker), all dark when the nearest is behind the farthest (PCF only; PCSS's cone
        // test may count no blocker there). Exact: the same answer the taps would give.
        vec2 size = vec2(textureSize(u_shadow_map, 0));
        ivec2 tile = min(ivec2(s.xy * size) / u_shadow_bounds_tile,
                         textureSize(u_shadow_bounds, 0) - 1);
        vec4 b = texelFetch(u_shadow_bounds, tile, 0);
        float radius = sun_shadow_mode() == 2 ? u_shadow_max_radius * u_shadow_texel
                                          : u_shadow_pcf_radius * u_shadow_texel;
        vec2 reach = radius / u_shadow_extent + 1.5 / size;  // uv, taps plus their gather
        float spread = dot(abs(grad), reach);
        float ref = s.z - bias;
        vec2 bounds = sun_shadow_mode() == 2 ? b.zw : b.xy;
        if (ref + spread <= bounds.x) return 1.0;
        if (sun_shadow_mode() == 1 && ref - spread > bounds.y) return 0.0;
        // Lit on a plane: a tap at texel centre t (within `reach` of the receiver) compares the
        // stored depth, at least c + g . (t - centre) + r, with ref + grad . (t - receiver); the
        // difference is at least `slack` everywhere in the reach, so slack >= 0 lights every
        // tap (PCSS: no blocker). Exact as well, and true on slanted sunlit surfaces, where the
        // bounds above are not.
        int side = sun_shadow_mode() == 2 ? textureSize(u_shadow_bounds, 0).x : 0;
        vec4 plane = texelFetch(u_shadow_planes, tile + ivec2(side, 0), 0);
        vec2 from_centre = s.xy * size - (vec2(tile) + 0.5) * float(u_shadow_bounds_tile);
        float slack = plane.x + dot(plane.yz, from_centre) + plane.w - ref
                    - dot(abs(plane.yz - grad / size), reach * size);
        if (slack >= 0.0) return 1.0;
    }
    mat2 rot = shadow_rotation();
    if (sun_shadow_mode() == 2) return shadow_pcss(s, grad, bias, rot);
    return shadow_pcf(s, grad, bias, u_shadow_pcf_radius * u_shadow_texel, rot);
}

#endif  // FRAGMENT_SHADER
#endif  // SHADOW_GLSL
