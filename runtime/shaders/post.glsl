// Exposure, Khronos PBR Neutral tone mapping, sRGB encoding. The only place radiance becomes
// display values.
#ifdef VERTEX_SHADER
out vec2 v_uv;
void main() {
    // Full-screen triangle from gl_VertexID.
    vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);
    v_uv = p;
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
#endif

#ifdef FRAGMENT_SHADER
in vec2 v_uv;
uniform sampler2D u_hdr;
uniform float u_exposure;   // linear multiplier, 2^EV
// runtime/debug_views.py: 0 the frame (exposure, tone mapping, sRGB), 1 a colour channel
// (sRGB only), 2 a data channel (as it is: normals, roughness, metallic, AO)
uniform int u_output;
layout(location = 0) out vec4 out_color;

// Khronos PBR Neutral tone mapper (Khronos 3D Commerce, 2024), reference implementation.
vec3 pbr_neutral(vec3 color) {
    const float start_compression = 0.8 - 0.04;
    const float desaturation = 0.15;
    float x = min(color.r, min(color.g, color.b));
    float offset = x < 0.08 ? x - 6.25 * x * x : 0.04;
    color -= offset;
    float peak = max(color.r, max(color.g, color.b));
    if (peak < start_compression) return color;
    const float d = 1.0 - start_compression;
    float new_peak = 1.0 - d * d / (peak + d - start_compression);
    color *= new_peak / peak;
    float g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    return mix(color, new_peak * vec3(1.0), g);
}

vec3 srgb_encode(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}

void main() {
    vec3 hdr = texture(u_hdr, v_uv).rgb;
    if (u_output == 1) out_color = vec4(srgb_encode(hdr), 1.0);
    else if (u_output == 2) out_color = vec4(clamp(hdr, 0.0, 1.0), 1.0);
    else out_color = vec4(srgb_encode(pbr_neutral(max(hdr * u_exposure, 0.0))), 1.0);
}
#endif
