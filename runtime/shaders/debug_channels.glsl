// Debug views of the material channels (runtime/debug_views.py): what pbr.glsl reads before
// any lighting. u_debug_channel: 0 lit (no debug view), 1 base colour (linear; the post pass
// encodes it to sRGB), 2 world shading normal as n * 0.5 + 0.5, 3 roughness, 4 metallic,
// 5 ambient occlusion factor, 6 lightmap radiance (black where a surface has none).
uniform int u_debug_channel;

vec3 debug_channel(vec3 base, vec3 N, float roughness, float metallic, float ao,
                   vec3 lightmap) {
    if (u_debug_channel == 1) return base;
    if (u_debug_channel == 2) return N * 0.5 + 0.5;
    if (u_debug_channel == 3) return vec3(roughness);
    if (u_debug_channel == 4) return vec3(metallic);
    if (u_debug_channel == 5) return vec3(ao);
    return lightmap;
}
