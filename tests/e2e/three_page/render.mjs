// Render one camera preset of an exported .glb with three.js, the way an app would load it:
// GLTFLoader + KTX2Loader (KHR_texture_basisu), the .hdr through RGBELoader and PMREM as
// scene.environment, the sun and lamps from KHR_lights_punctual, the lightmap from the
// materials' extras.lightmap (bake/export_glb.py). Query: ?glb=&hdr=&w=&h=&view=(JSON preset)
// &exposure=EV&mask=1 (white where a material is metallic, black elsewhere, unlit; the
// meshes named in &exclude=a,b black too) or &lightmap_only=1 (lit by the lightmap alone).
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
import { KTX2Loader } from "three/addons/loaders/KTX2Loader.js";
import { RGBELoader } from "three/addons/loaders/RGBELoader.js";

const q = new URLSearchParams(location.search);
const width = Number(q.get("w")), height = Number(q.get("h"));
const view = JSON.parse(q.get("view"));
const exclude = new Set((q.get("exclude") || "").split(",")); // meshes left out of the mask
window.__errors = [];
window.addEventListener("error", (e) => window.__errors.push(String(e.message)));

// The lightmap holds all diffuse light but the sun's and the lamps' (the sky's included), so
// the environment's diffuse term is dropped where a lightmap is bound: light counted once.
const NO_IBL_DIFFUSE = THREE.ShaderChunk.lights_fragment_maps.replace(
  "iblIrradiance += getIBLIrradiance( geometryNormal );", "");

function useLightmap(material, texture, ref) {
  texture.channel = ref.texCoord;
  texture.colorSpace = THREE.SRGBColorSpace;
  material.lightMap = texture;
  material.lightMapIntensity = ref.intensity;
  material.onBeforeCompile = (shader) => {
    shader.fragmentShader = shader.fragmentShader.replace(
      "#include <lights_fragment_maps>", NO_IBL_DIFFUSE);
  };
  material.customProgramCacheKey = () => "seacabin-lightmap";
  material.needsUpdate = true;
}

async function main() {
  const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  renderer.setSize(width, height);
  renderer.outputColorSpace = THREE.SRGBColorSpace;
  renderer.toneMapping = THREE.NeutralToneMapping; // Khronos PBR Neutral, as seacabin-view
  renderer.toneMappingExposure = Math.pow(2, Number(q.get("exposure") || 0));
  renderer.shadowMap.enabled = true;
  renderer.shadowMap.type = THREE.PCFSoftShadowMap;
  document.body.appendChild(renderer.domElement);

  const ktx2 = new KTX2Loader().setTranscoderPath("./three/examples/jsm/libs/basis/");
  ktx2.detectSupport(renderer);
  const loader = new GLTFLoader().setKTX2Loader(ktx2);
  const [gltf, hdr] = await Promise.all([
    loader.loadAsync(q.get("glb")),
    q.get("hdr") ? new RGBELoader().loadAsync(q.get("hdr")) : Promise.resolve(null),
  ]);
  const scene = new THREE.Scene(); // background and environment work on a Scene only
  scene.add(gltf.scene);
  if (hdr) {
    hdr.mapping = THREE.EquirectangularReflectionMapping;
    const pmrem = new THREE.PMREMGenerator(renderer);
    scene.environment = pmrem.fromEquirectangular(hdr).texture;
    scene.background = hdr;
  }
  const jobs = [];
  const suns = [];
  scene.traverse((o) => {
    if (o.isMesh) {
      o.castShadow = o.receiveShadow = true;
      // Open shells (a roof plane) cast from both faces; three.js' default for a one-sided
      // material draws only its back faces into the shadow map.
      o.material.shadowSide = THREE.DoubleSide;
      const ref = o.material.userData.lightmap;
      if (ref && !o.material.userData.lightmapBound) {
        o.material.userData.lightmapBound = true;
        jobs.push(gltf.parser.getDependency("texture", ref.index)
          .then((t) => useLightmap(o.material, t, ref)));
      }
    }
    if (o.isDirectionalLight) suns.push(o);
  });
  const box = new THREE.Box3().setFromObject(scene);
  const size = box.getSize(new THREE.Vector3()).length();
  const centre = box.getCenter(new THREE.Vector3());
  for (const sun of suns) {
    // A real-time shadow map over the whole scene (seacabin-view's is baked); the light keeps
    // its direction, now from a position outside the scene toward its centre.
    const dir = new THREE.Vector3(0, 0, -1).applyQuaternion(sun.getWorldQuaternion(new THREE.Quaternion()));
    sun.removeFromParent();
    scene.add(sun, sun.target);
    sun.position.copy(centre).addScaledVector(dir, -2 * size);
    sun.target.position.copy(centre);
    sun.castShadow = true;
    sun.shadow.mapSize.set(2048, 2048);
    sun.shadow.bias = -0.0005;
    sun.shadow.normalBias = 0.02;
    const cam = sun.shadow.camera;
    cam.left = cam.bottom = -size / 2;
    cam.right = cam.top = size / 2;
    cam.near = 0.1;
    cam.far = 4 * size;
    cam.updateProjectionMatrix();
  }
  await Promise.all(jobs);
  if (q.get("lightmap_only")) {
    // The lightmap's light alone: no sun, no lamp, no environment light (the sky stays behind).
    scene.environmentIntensity = 0;
    scene.traverse((o) => { if (o.isLight) o.intensity = 0; });
  }
  if (q.get("mask")) {
    // Metallic texels: metalness is ARM's blue channel times metalness; shown unlit.
    scene.background = new THREE.Color(0, 0, 0);
    scene.environment = null;
    scene.traverse((o) => {
      if (!o.isMesh) return;
      const m = o.material;
      const mask = new THREE.MeshBasicMaterial({ color: 0x000000 });
      if (m.metalnessMap && !exclude.has(o.name)) {
        mask.color.setScalar(m.metalness);
        mask.map = m.metalnessMap;
        mask.onBeforeCompile = (s) => {
          s.fragmentShader = s.fragmentShader.replace(
            "#include <map_fragment>",
            "diffuseColor.rgb *= texture2D( map, vMapUv ).b;");
        };
      }
      o.material = mask;
    });
    renderer.toneMapping = THREE.NoToneMapping;
    renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
  }

  const camera = new THREE.PerspectiveCamera(
    THREE.MathUtils.radToDeg(view.yfov), width / height, view.near, view.far);
  camera.position.fromArray(view.position);
  camera.up.fromArray(view.up);
  camera.lookAt(new THREE.Vector3().fromArray(view.position).add(new THREE.Vector3().fromArray(view.forward)));
  renderer.render(scene, camera);
  window.__info = {
    lightmapped: jobs.length,
    environment: hdr ? [hdr.image.width, hdr.image.height, Array.from(hdr.image.data.slice(0, 4))] : null,
    lights: scene.getObjectsByProperty("isLight", true).map((l) => [l.type, l.intensity]),
  };
  window.__done = true;
}

main().catch((e) => { window.__errors.push(String(e && e.stack || e)); window.__done = true; });
