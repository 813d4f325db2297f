// Fragment stage of the PBR pass's depth pre-pass (runtime/passes/pbr.py): depth only, with
// pbr.glsl's own vertex stage, so the shading pass that follows meets exactly these depths
// and shades each visible pixel once (no cost for what a nearer surface later hides).
#ifdef FRAGMENT_SHADER
void main() {}
#endif
