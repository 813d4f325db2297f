// The PBR pass's deferred shading (runtime/passes/pbr.py): one full-screen triangle that
// lights every pixel's Surface from the G-buffer (runtime/gbuffer.py, written by pbr.glsl with
// PBR_GBUFFER) with the same pbr_lighting.glsl as the forward path, and adds it to the
// emission already in the HDR target (blending ONE, ONE).
//
// Why: a software rasterizer runs a fragment shader on 8 pixels at once and pays for all 8
// wherever a triangle covers fewer of them (GPUs pay the same way per 2x2 quad): in the cabin
// the forward pass filled 61-71% of those lanes. Here the triangle covers the screen, so the
// lighting, most of the pass's cost, runs once a pixel with full lanes.
//
// Light classes (where the driver has ARB_shader_stencil_export): compiled with PBR_CLASSIFY,
// this file copies each pixel's light_class (pbr_lighting.glsl; the G-buffer pass packed it in
// g_material: gbuffer_pack.glsl) to the stencil buffer, over the bit CLASS_STENCIL that marks a surface
// (the sky keeps the frame's 0). Then one draw a class, stencil EQUAL to it, runs a program
// compiled with LIGHT_CLASS, which leaves out the terms no pixel of that class needs. A GPU
// skips a branch its whole warp agrees on; a software rasterizer runs every branch (under a
// mask) and skips only a loop's further turns, so there the classes are how a pixel pays only
// for its own light.
#ifdef PBR_CLASSIFY
#extension GL_ARB_shader_stencil_export : require
#endif
#include "pbr_lighting.glsl"
#include "gbuffer_pack.glsl"

#ifdef VERTEX_SHADER
void main() {
    vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2) * 2.0 - 1.0;
    gl_ClipDistance[0] = 1.0;
    // On the far plane, tested GREATER against the G-buffer's depth: drawn where a surface is.
    gl_Position = vec4(p, 1.0, 1.0);
}
#endif

#ifdef FRAGMENT_SHADER
uniform sampler2D g_world_ao;
uniform usampler2D g_normals;
uniform usampler2D g_material;

#ifdef PBR_CLASSIFY
void main() {
    // One fetch: a class computed here from the whole G-buffer cost llvmpipe five times this.
    uvec4 material = texelFetch(g_material, ivec2(gl_FragCoord.xy), 0);
    gl_FragStencilRefARB = CLASS_STENCIL | packed_light_class(material);
}
#else
layout(location = 0) out vec4 out_color;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    Surface s = unpack_surface(texelFetch(g_world_ao, p, 0), texelFetch(g_normals, p, 0),
                               texelFetch(g_material, p, 0));
    out_color = vec4(surface_radiance(s), 0.0);  // alpha: the emission's 1 stays 1
}
#endif
#endif
