"""The material passes blender_scripts/bake_materials.py bakes, in order; no bpy here, so the
scene step (bake/steps/scene.py) splits them into Cycles jobs from the same list."""

PASSES = ("base_color", "roughness", "metallic", "emission", "normal", "ao")
EMIT_PASSES = ("base_color", "roughness", "metallic", "emission")
