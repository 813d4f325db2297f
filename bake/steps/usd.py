"""Step `usd`: the baked glTF scene as USD (scene.usda), for DCC tools and USD viewers.

Meshes in world space under /Scene/Geometry, one UsdPreviewSurface material per glTF material
under /Scene/Materials reading the SAME texture files as the glTF (./textures/..., relative to
scene.usda, which sits beside scene.gltf in baked/<scene>/): diffuseColor from the sRGB base
colour, roughness / metallic / occlusion from the G / B / R channels of the one ARM image, the
tangent-space normal map through scale 2, bias -1. Y up, metres (glTF's own convention).
glTF puts the texture origin top-left, USD bottom-left: st = (u, 1 - v).

Lights (UsdLux, under /Scene/Lights) and the camera presets (UsdGeom.Camera, under
/Scene/Cameras) keep the glTF nodes' transforms: both schemas, like KHR_lights_punctual and glTF
cameras, look down local -Z with +Y up. UsdLux leaves light units to the renderer; the values
written are the ones Blender's USD importer reads back as the source's watts (normalize on):
a point or spot lamp of P watts has intensity P / pi, a sun of E W/m² intensity E / 4 and
`angle` half its angular diameter in degrees; a spot's cone angle is its half angle and its
softness Blender's blend (1 - inner / outer). The glTF holds candela and lux
(blender_scripts/export_scene.py); runtime/gltf_model.py reads them back as radiant intensity
I = P / (4 pi) W/sr for lamps and E W/m² for the sun, the units used here. A camera keeps the glTF's
vertical field of view on a 24 mm-high aperture (apertures and focal length in tenths of a
scene unit, as UsdGeom.Camera specifies).

The stage is checked with USD's validation framework before it is published: in usd-core 26.x
it replaces UsdUtils.ComplianceChecker (removed there) and runs the same rules (stage metadata,
shader/Sdr conformance, normal-map encoding, material binding, encapsulation, missing files).
"""

from __future__ import annotations

import logging
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pxr import Gf, Sdf, Tf, Usd, UsdGeom, UsdLux, UsdShade, UsdValidation, Vt

from seacabin.runtime import gltf_model
from seacabin.runtime.contract import MarkersData, SceneData, UsdData
from seacabin.runtime.gltf_model import CameraNode, GltfError, Light, Material, TextureRef

from ..errors import BakeError
from ..pipeline import StepContext

log = logging.getLogger(__name__)

NAME = "usd"
DEPENDS: tuple[str, ...] = ("scene", "markers")
READS_BLEND = False
FILE = UsdData.FILE
APERTURE_HEIGHT = 0.24  # tenths of a metre: a 24 mm-high film back


@dataclass(frozen=True)
class Options:
    pass


PROFILES = {"preview": Options(), "final": Options()}


def _unique(name: str, taken: set[str]) -> str:
    base = Tf.MakeValidIdentifier(name or "unnamed")
    out, k = base, 1
    while out in taken:
        k += 1
        out = f"{base}_{k}"
    taken.add(out)
    return out


def _texture(
    stage, material_path: Sdf.Path, name: str, ref: TextureRef, gltf_dir: Path, st, raw: bool
):
    shader = UsdShade.Shader.Define(stage, material_path.AppendChild(name))
    shader.CreateIdAttr("UsdUVTexture")
    rel = Path(os.path.relpath(ref.image.resolve(), gltf_dir.resolve())).as_posix()
    shader.CreateInput("file", Sdf.ValueTypeNames.Asset).Set(Sdf.AssetPath(f"./{rel}"))
    shader.CreateInput("st", Sdf.ValueTypeNames.Float2).ConnectToSource(st)
    shader.CreateInput("wrapS", Sdf.ValueTypeNames.Token).Set("repeat")
    shader.CreateInput("wrapT", Sdf.ValueTypeNames.Token).Set("repeat")
    shader.CreateInput("sourceColorSpace", Sdf.ValueTypeNames.Token).Set("raw" if raw else "sRGB")
    return shader


def _material(stage, path: Sdf.Path, mat: Material, gltf_dir: Path) -> UsdShade.Material:
    material = UsdShade.Material.Define(stage, path)
    surface = UsdShade.Shader.Define(stage, path.AppendChild("PreviewSurface"))
    surface.CreateIdAttr("UsdPreviewSurface")
    material.CreateSurfaceOutput().ConnectToSource(surface.ConnectableAPI(), "surface")
    reader = UsdShade.Shader.Define(stage, path.AppendChild("TexCoord"))
    reader.CreateIdAttr("UsdPrimvarReader_float2")
    reader.CreateInput("varname", Sdf.ValueTypeNames.String).Set("st")
    st = reader.CreateOutput("result", Sdf.ValueTypeNames.Float2)
    inp = surface.CreateInput
    if mat.base_color_texture is not None:
        tex = _texture(stage, path, "BaseColor", mat.base_color_texture, gltf_dir, st, raw=False)
        rgb = tex.CreateOutput("rgb", Sdf.ValueTypeNames.Float3)
        inp("diffuseColor", Sdf.ValueTypeNames.Color3f).ConnectToSource(rgb)
    else:
        inp("diffuseColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(*mat.base_color[:3]))
    arm = mat.metallic_roughness_texture or mat.occlusion_texture
    if arm is not None:
        tex = _texture(stage, path, "ARM", arm, gltf_dir, st, raw=True)
        for channel, name in (("g", "roughness"), ("b", "metallic"), ("r", "occlusion")):
            out = tex.CreateOutput(channel, Sdf.ValueTypeNames.Float)
            inp(name, Sdf.ValueTypeNames.Float).ConnectToSource(out)
    else:
        inp("roughness", Sdf.ValueTypeNames.Float).Set(float(mat.roughness))
        inp("metallic", Sdf.ValueTypeNames.Float).Set(float(mat.metallic))
    if mat.normal_texture is not None:
        tex = _texture(stage, path, "Normal", mat.normal_texture, gltf_dir, st, raw=True)
        # [0, 1] -> [-1, 1]: what UsdPreviewSurface's normal input expects (and checks).
        tex.CreateInput("scale", Sdf.ValueTypeNames.Float4).Set(Gf.Vec4f(2, 2, 2, 1))
        tex.CreateInput("bias", Sdf.ValueTypeNames.Float4).Set(Gf.Vec4f(-1, -1, -1, 0))
        rgb = tex.CreateOutput("rgb", Sdf.ValueTypeNames.Float3)
        inp("normal", Sdf.ValueTypeNames.Normal3f).ConnectToSource(rgb)
    return material


def _place(prim, world: np.ndarray) -> None:
    """Give an Xformable prim the glTF node's world matrix (USD multiplies row vectors)."""
    UsdGeom.Xformable(prim).AddTransformOp().Set(Gf.Matrix4d(world.T.tolist()))


def _world(light: Light) -> np.ndarray:
    """Light-to-world matrix: -Z along the light's travel, at its position."""
    forward = -np.asarray(light.direction, np.float64)  # local +Z points back along the light
    up = np.array([0.0, 1.0, 0.0]) if abs(forward[1]) < 0.99 else np.array([1.0, 0.0, 0.0])
    x = np.cross(up, forward)
    x /= np.linalg.norm(x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, np.cross(forward, x), forward, light.position
    return m


def _light(stage, path: str, light: Light, sun_angle: float) -> None:
    if light.type == "directional":
        lux = UsdLux.DistantLight.Define(stage, path)
        lux.CreateIntensityAttr(light.intensity / 4.0)
        lux.CreateAngleAttr(float(np.degrees(sun_angle)) / 2.0)
    else:
        lux = UsdLux.SphereLight.Define(stage, path)
        lux.CreateIntensityAttr(4.0 * light.intensity)  # P / pi with P = 4 pi I
        lux.CreateRadiusAttr(0.0)
        lux.CreateTreatAsPointAttr(True)
        if light.type == "spot":
            shaping = UsdLux.ShapingAPI.Apply(lux.GetPrim())
            outer = max(light.outer_cone, 1e-6)
            shaping.CreateShapingConeAngleAttr(float(np.degrees(outer)))
            shaping.CreateShapingConeSoftnessAttr(float(1.0 - light.inner_cone / outer))
    lux.CreateColorAttr(Gf.Vec3f(*light.color))
    lux.CreateNormalizeAttr(True)
    _place(lux, _world(light))


def _camera(stage, path: str, cam: CameraNode) -> None:
    camera = UsdGeom.Camera.Define(stage, path)
    camera.CreateProjectionAttr(UsdGeom.Tokens.perspective)
    camera.CreateVerticalApertureAttr(APERTURE_HEIGHT)
    camera.CreateHorizontalApertureAttr(APERTURE_HEIGHT * (cam.aspect or 16.0 / 9.0))
    camera.CreateFocalLengthAttr(0.5 * APERTURE_HEIGHT / np.tan(0.5 * cam.yfov))
    far = cam.zfar if cam.zfar is not None else 1e4 * cam.znear
    camera.CreateClippingRangeAttr(Gf.Vec2f(cam.znear, far))
    _place(camera, cam.world)


def write_usd(gltf_path: Path, usd_path: Path, sun_angle: float = 0.0) -> dict:
    """Write `usd_path` from the baked glTF; texture paths are relative to `gltf_path`'s folder.
    `sun_angle`: the sun's angular diameter (radians), which glTF has no field for."""
    model = gltf_model.load_model(gltf_path)
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    root = UsdGeom.Xform.Define(stage, "/Scene")
    stage.SetDefaultPrim(root.GetPrim())
    Usd.ModelAPI(root).SetKind("component")
    UsdGeom.Scope.Define(stage, "/Scene/Geometry")
    UsdGeom.Scope.Define(stage, "/Scene/Materials")
    taken_mats: set[str] = set()
    materials: dict[int, UsdShade.Material] = {}
    for index in sorted({p.material for p in model.primitives}):
        m = model.materials[index]
        path = Sdf.Path(f"/Scene/Materials/{_unique(m.name, taken_mats)}")
        materials[index] = _material(stage, path, m, gltf_path.parent)
    taken: set[str] = set()
    for prim in model.primitives:
        mesh = UsdGeom.Mesh.Define(stage, f"/Scene/Geometry/{_unique(prim.node_name, taken)}")
        tris = prim.indices.reshape(-1, 3)
        mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
        mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(prim.positions.astype(np.float32)))
        mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(tris), 3, np.int32)))
        mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(tris.ravel().astype(np.int32)))
        mesh.CreateNormalsAttr(Vt.Vec3fArray.FromNumpy(prim.normals.astype(np.float32)))
        mesh.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
        st = np.column_stack([prim.uvs[:, 0], 1.0 - prim.uvs[:, 1]]).astype(np.float32)
        primvar = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar(
            "st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.vertex
        )
        primvar.Set(Vt.Vec2fArray.FromNumpy(st))
        mesh.CreateExtentAttr(UsdGeom.Mesh.ComputeExtent(mesh.GetPointsAttr().Get()))
        material = model.materials[prim.material]
        mesh.CreateDoubleSidedAttr(bool(material.double_sided))
        binding = UsdShade.MaterialBindingAPI.Apply(mesh.GetPrim())
        binding.Bind(materials[prim.material])
    UsdGeom.Scope.Define(stage, "/Scene/Lights")
    names: set[str] = set()
    for light in model.lights:
        _light(stage, f"/Scene/Lights/{_unique(light.name, names)}", light, sun_angle)
    UsdGeom.Scope.Define(stage, "/Scene/Cameras")
    names = set()
    for cam in model.cameras:
        _camera(stage, f"/Scene/Cameras/{_unique(cam.name, names)}", cam)
    stage.GetRootLayer().Export(str(usd_path))
    return {"meshes": len(model.primitives), "materials": len(materials)}


def validate_usd(path: Path, warnings: bool = False) -> list[str]:
    """Problems USD's validators find in `path`, one line each: errors, and warnings too when
    `warnings` is set."""
    stage = Usd.Stage.Open(str(path))
    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    kinds = {UsdValidation.ValidationErrorType.Error}
    if warnings:
        kinds.add(UsdValidation.ValidationErrorType.Warn)
    errors = UsdValidation.ValidationContext(validators).Validate(stage)
    return [f"{e.GetIdentifier()}: {e.GetMessage()}" for e in errors if e.GetType() in kinds]


def run(ctx: StepContext, options: Options) -> UsdData:
    scene = ctx.deps["scene"]
    gltf = scene.path(scene.read(SceneData).gltf)
    with tempfile.TemporaryDirectory(prefix="seacabin-usd-") as tmp:
        # Lay the stage beside its textures, as in the baked set, so the check sees them.
        check_dir = Path(tmp)
        for rel in scene.files:
            if rel.startswith("textures/"):
                (check_dir / rel).parent.mkdir(parents=True, exist_ok=True)
                os.symlink(scene.path(rel), check_dir / rel)
        try:
            sun_angle = ctx.deps["markers"].read(MarkersData).sun.angle
            info = write_usd(gltf, check_dir / FILE, sun_angle)
        except GltfError as exc:
            raise BakeError(gltf, exc.problem) from None
        ctx.progress(0.6)  # about as long as writing the stage: the validators
        problems = validate_usd(check_dir / FILE)
        if problems:
            raise BakeError(ctx.out_dir / FILE, f"USD validation failed: {problems[0]}")
        shutil.copyfile(check_dir / FILE, ctx.out_dir / FILE)
    return UsdData(usd=FILE, **info)
