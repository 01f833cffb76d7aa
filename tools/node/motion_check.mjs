// Plays a glb's first animation in three.js (GLTFLoader + AnimationMixer, as a game engine
// or a web viewer would) and prints, at each requested time, every bone's world position and
// the lowest skinned vertex, as one JSON object on stdout. It sits in tools/node so that
// 'three' resolves to tools/node/node_modules.
//
//   node tools/node/motion_check.mjs FILE.glb [--clip=NAME] [TIME_S ...]   (no times: the clip's middle;
//                                                                        default clip: the first)
import fs from 'fs';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';

const [file, ...rest] = process.argv.slice(2);
const wanted = rest.find((a) => a.startsWith('--clip='))?.slice('--clip='.length);
const args = rest.filter((a) => !a.startsWith('--clip='));
const buf = fs.readFileSync(file);
const data = buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength);
const gltf = await new GLTFLoader().parseAsync(data, '');
if (gltf.animations.length === 0) {
  console.error(`${file}: no animation`);
  process.exit(1);
}
const clip = wanted === undefined ? gltf.animations[0] : gltf.animations.find((a) => a.name === wanted);
if (!clip) {
  console.error(`${file}: no animation ${wanted}`);
  process.exit(1);
}
const scene = gltf.scene;
const mixer = new THREE.AnimationMixer(scene);
// Played once and held at the end, so the last frame is the clip's last, not its first again.
const action = mixer.clipAction(clip);
action.setLoop(THREE.LoopOnce, 1);
action.clampWhenFinished = true;
action.play();

let skinned = null;
scene.traverse((o) => { if (o.isSkinnedMesh && !skinned) skinned = o; });
const bones = skinned ? skinned.skeleton.bones : [];

const times = args.length ? args.map(Number) : [clip.duration / 2];
const out = { clip: clip.name, duration: clip.duration, samples: [] };
const p = new THREE.Vector3();
for (const t of times) {
  mixer.setTime(t);
  scene.updateMatrixWorld(true);
  if (skinned) skinned.skeleton.update();
  const at = {};
  for (const b of bones) {
    b.getWorldPosition(p);
    at[b.name] = [p.x, p.y, p.z];
  }
  let minY = Infinity;
  if (skinned) {
    const n = skinned.geometry.attributes.position.count;
    for (let i = 0; i < n; i++) {
      skinned.getVertexPosition(i, p);
      p.applyMatrix4(skinned.matrixWorld);
      if (p.y < minY) minY = p.y;
    }
  }
  out.samples.push({ time: t, bones: at, lowest_vertex: minY });
}
console.log(JSON.stringify(out));
