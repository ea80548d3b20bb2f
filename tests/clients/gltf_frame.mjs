// Shared by render_gltf.js (in Node, no rendering) and render_gltf.html (in Chromium): loads a
// glTF with three.js's GLTFLoader, poses it at a time with an AnimationMixer, reports what a client
// sees at that time, and builds the one camera and light rig every render uses. Both sides run this
// same code so the numbers Node reports and the pictures Chromium takes describe the same pose.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
// three.js's own decoder for EXT_meshopt_compression (`genusmap morph --compress meshopt`).
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';

export { THREE };

// Parses GLB (or JSON glTF without external files) bytes; EXT_meshopt_compression is decoded by
// three.js's MeshoptDecoder, KHR_mesh_quantization read by GLTFLoader itself. Resolves to
// {gltf, scene, mixer, clip, action, duration}; mixer, clip and action are null when the file has
// no animation.
// Clip 0 plays once and holds its last pose (LoopOnce + clampWhenFinished): with the default
// LoopRepeat, time = duration would wrap back to the first pose.
export function loadGltf(arrayBuffer) {
  return new Promise((resolve, reject) => {
    const loader = new GLTFLoader().setMeshoptDecoder(MeshoptDecoder);
    loader.parse(arrayBuffer, '', (gltf) => {
      const scene = gltf.scene;
      let mixer = null;
      let clip = null;
      let action = null;
      if (gltf.animations.length > 0) {
        clip = gltf.animations[0];
        mixer = new THREE.AnimationMixer(scene);
        action = mixer.clipAction(clip);
        action.setLoop(THREE.LoopOnce, 1);
        action.clampWhenFinished = true;
        action.play();
      }
      resolve({ gltf, scene, mixer, clip, action, duration: clip ? clip.duration : 0 });
    }, (err) => reject(err instanceof Error ? err : new Error(String(err))));
  });
}

// Parses a requested time: seconds ("0.5"), a share of the clip ("50%") or "end". Returns the
// time applied, clamped to [0, duration], or null when the file has no animation (time ignored).
export function resolveTime(spec, duration, hasClip) {
  if (!hasClip) return null;
  const s = String(spec).split('@')[0].trim();
  let t;
  if (s === 'end') t = duration;
  else if (s.endsWith('%')) t = (parseFloat(s) / 100) * duration;
  else t = parseFloat(s);
  if (!Number.isFinite(t)) throw new Error(`bad time '${spec}'`);
  return Math.min(Math.max(t, 0), duration);
}

// A time may name a KHR_materials_variants variant after '@' ("end@target"): the frame is drawn with
// that variant's materials, as an application that offers the file's variants (model-viewer, a
// material switcher) shows them; without one, every mesh's default material. three.js's GLTFLoader
// keeps the extension's data but applies no variant itself: this does, through the loader's own
// material cache (parser.getDependency) and its node-to-primitive associations.
export async function applyVariant(loaded, timeSpec) {
  const parts = String(timeSpec).split('@');
  const name = parts.length > 1 ? parts[1].trim() : null;
  const parser = loaded.gltf.parser;
  const variants = parser.json.extensions?.KHR_materials_variants?.variants ?? [];
  const wanted = name === null ? -1 : variants.findIndex((v) => v.name === name);
  if (name !== null && wanted < 0) throw new Error(`no material variant '${name}'`);
  const meshes = [];
  loaded.scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
  for (const mesh of meshes) {
    if (mesh.userData.defaultMaterial === undefined) mesh.userData.defaultMaterial = mesh.material;
    let material = mesh.userData.defaultMaterial;
    const association = parser.associations.get(mesh);
    if (wanted >= 0 && association && association.meshes !== undefined) {
      const primitive = parser.json.meshes[association.meshes].primitives[association.primitives ?? 0];
      const mappings = primitive.extensions?.KHR_materials_variants?.mappings ?? [];
      const mapping = mappings.find((m) => m.variants.includes(wanted));
      if (mapping) {
        // As GLTFLoader finishes a primitive's own material: vertex colours on when it has COLOR_0.
        const base = await parser.getDependency('material', mapping.material);
        const key = `variant:${mapping.material}:${mesh.userData.defaultMaterial.vertexColors}`;
        if (!parser.cache.get(key)) {
          const finished = base.clone();
          finished.vertexColors = mesh.userData.defaultMaterial.vertexColors;
          parser.cache.add(key, finished);
        }
        material = parser.cache.get(key);
      }
    }
    mesh.material = material;
  }
}

// Poses the loaded file at a time (see resolveTime) and updates world matrices. The action is
// reset first: once a LoopOnce action has reached its end, clampWhenFinished pauses it, and a later
// mixer.setTime would then leave it at time 0 (poses must not depend on the previous request).
//
// "weight=W" instead of a time sets every mesh's morph target influences to W, as an application
// drives a file without animation (the metamesh `genusmap map` writes: weight 1 shows DST's shape);
// the applied time is then null.
export function pose(loaded, timeSpec) {
  const weight = /^weight=([0-9]*\.?[0-9]+)$/.exec(String(timeSpec).split('@')[0].trim());
  if (weight) {
    const w = parseFloat(weight[1]);
    loaded.scene.traverse((o) => {
      if (o.isMesh && o.morphTargetInfluences) o.morphTargetInfluences.fill(w);
    });
    loaded.scene.updateMatrixWorld(true);
    return null;
  }
  const applied = resolveTime(timeSpec, loaded.duration, loaded.mixer !== null);
  if (applied !== null) {
    loaded.action.reset().play();
    loaded.mixer.setTime(applied);
  }
  loaded.scene.updateMatrixWorld(true);
  return applied;
}

// A node scaled to zero on all three axes is how glTF animates visibility (spec: "a mechanism to
// animate visibility"); three.js still draws it, as nothing. A mesh counts as visible when neither
// it nor an ancestor is hidden or scaled to zero.
function isShown(object) {
  for (let o = object; o; o = o.parent) {
    if (!o.visible) return false;
    if (o.scale.x === 0 && o.scale.y === 0 && o.scale.z === 0) return false;
  }
  return true;
}

// What a client sees in the posed scene: the number of meshes (three.js makes one Mesh per glTF
// primitive), how many are visible, and each mesh's morph target influences (an empty list for a
// mesh without targets), in scene traversal order.
export function frameStats(loaded) {
  const meshes = [];
  loaded.scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
  return {
    clips: loaded.gltf.animations.length,
    duration: loaded.duration,
    meshes: meshes.length,
    visibleMeshes: meshes.filter(isShown).length,
    influences: meshes.map((m) => Array.from(m.morphTargetInfluences || [])),
  };
}

// The vertices of every visible mesh as three.js places them in the posed scene: morph targets
// applied as the mixer set their influences (Mesh.getVertexPosition, the CPU twin of the shader),
// normalised integers read as the accessor says, then the world matrix (dequantization and
// visibility nodes included). One entry per visible mesh in traversal order: {name, positions:
// [x, y, z, ...]}.
export function worldPositions(loaded) {
  const out = [];
  const v = new THREE.Vector3();
  loaded.scene.traverse((o) => {
    if (!o.isMesh || !isShown(o)) return;
    const count = o.geometry.attributes.position.count;
    const positions = new Array(3 * count);
    for (let i = 0; i < count; i++) {
      o.getVertexPosition(i, v).applyMatrix4(o.matrixWorld);
      positions[3 * i] = v.x;
      positions[3 * i + 1] = v.y;
      positions[3 * i + 2] = v.z;
    }
    out.push({ name: o.name, positions });
  });
  return out;
}

// Parses "x,y,z" (or a longer list) into numbers.
export function parseVector(text, count, what) {
  const v = String(text).split(',').map(Number);
  if (v.length !== count || !v.every(Number.isFinite)) throw new Error(`bad ${what} '${text}'`);
  return v;
}

// The camera and lights, from the box (minx,miny,minz,maxx,maxy,maxz), the view direction (where
// the camera looks) and the up vector only, so renders of different files given the same box are
// comparable pixel by pixel. The camera sits on the box centre minus the view direction, far enough
// for the box's bounding sphere to fill the 30 degree field of view; the directional light comes
// from behind the camera, up and to the right, so silhouettes and shading are both visible.
export function makeCameraAndLights(box, view, up, aspect) {
  const min = new THREE.Vector3(box[0], box[1], box[2]);
  const max = new THREE.Vector3(box[3], box[4], box[5]);
  const centre = min.clone().add(max).multiplyScalar(0.5);
  const radius = Math.max(max.clone().sub(min).length() / 2, 1e-9);
  const dir = new THREE.Vector3(...view);
  const upv = new THREE.Vector3(...up);
  if (dir.length() === 0 || upv.length() === 0) throw new Error('view and up must be non-zero');
  dir.normalize();
  upv.normalize();
  const right = new THREE.Vector3().crossVectors(dir, upv);
  if (right.length() < 1e-6) throw new Error('view and up must not be parallel');
  right.normalize();
  const fov = 30;
  const distance = radius / Math.sin(THREE.MathUtils.degToRad(fov / 2)) * 1.02;
  const camera = new THREE.PerspectiveCamera(fov, aspect, distance - radius * 1.5,
                                             distance + radius * 1.5);
  camera.near = Math.max(camera.near, distance * 1e-3);
  camera.position.copy(centre).addScaledVector(dir, -distance);
  camera.up.copy(upv);
  camera.lookAt(centre);
  camera.updateProjectionMatrix();
  camera.updateMatrixWorld(true);

  const ambient = new THREE.AmbientLight(0xffffff, 0.6);
  const sun = new THREE.DirectionalLight(0xffffff, 2.4);
  sun.position.copy(centre).addScaledVector(dir, -distance)
    .addScaledVector(upv, distance * 0.7).addScaledVector(right, distance * 0.5);
  sun.target.position.copy(centre);
  sun.updateMatrixWorld(true);
  sun.target.updateMatrixWorld(true);
  return { camera, lights: [ambient, sun, sun.target] };
}
