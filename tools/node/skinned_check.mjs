// Loads a glb in three.js (GLTFLoader, as a game engine or a web viewer would) and prints,
// as one JSON object on stdout, what it found: each skinned mesh with its vertex and bone
// counts, and how many plain point clouds. It sits in tools/node so that 'three' resolves
// to tools/node/node_modules.
//
//   node tools/node/skinned_check.mjs FILE.glb
import fs from 'fs';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';

const [file] = process.argv.slice(2);
const buf = fs.readFileSync(file);
const data = buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength);
const gltf = await new GLTFLoader().parseAsync(data, '');
const out = { skinned: [], points: 0 };
gltf.scene.traverse((o) => {
  if (o.isSkinnedMesh) {
    out.skinned.push({
      vertices: o.geometry.attributes.position.count,
      triangles: o.geometry.index ? o.geometry.index.count / 3 : o.geometry.attributes.position.count / 3,
      bones: o.skeleton.bones.map((b) => b.name),
    });
  } else if (o.isPoints) {
    out.points += 1;
  }
});
console.log(JSON.stringify(out));
