"""Image-based lighting bake: split-sum IBL (Karis 2013) for glTF's metallic-roughness BRDF.

- cubemap: GL/KTX2 cube orientation, equirect -> cube, texel solid angles, sampling, mips
- sh9: SH9 projection and irradiance (E/pi convention), exact irradiance cube map
- prefilter: GGX-prefiltered specular mips on the GPU (exact sums + filtered importance sampling)
- brdf_lut: the split-sum (A, B) LUT on the GPU
- ibl_set: write_ibl_set(), one environment's IBL files (bake/cli.py's `env` tool calls it)
"""
