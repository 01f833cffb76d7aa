#!/usr/bin/env node
// Loads a .vrm as a three.js application would (three's GLTFLoader with three-vrm's
// VRMLoaderPlugin, both installed in tools/node by tools/setup-test-env.sh) and prints one
// JSON object: what three-vrm found.
//
//   node tools/vrm_check.mjs FILE.vrm
//
// {
//   meta:     three-vrm's meta (metaVersion "1" for VRM 1.0), or null,
//   bones:    {humanBoneName: {raw, normalized, position, rotation}} for every bone it
//             found: the raw node's name, whether a normalized node exists, the raw node's
//             world position and local rotation at rest,
//   warnings: what three-vrm or three said on console.warn while loading
// }
// Exit status: 0 when it loaded as a VRM, 1 when it loaded without one, 2 on failure.
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const modules = path.join(path.dirname(fileURLToPath(import.meta.url)), 'node', 'node_modules');

// The ES modules, by file: a bare name would be looked up next to this script, not in
// tools/node. Their own imports of 'three' all resolve to the one three.module.js.
async function load(pkg, file) {
  return import(pathToFileURL(path.join(modules, pkg, file)).href);
}

async function main(file) {
  if (!file) {
    console.error('usage: node vrm_check.mjs FILE.vrm');
    return 2;
  }
  const warnings = [];
  console.warn = (...args) => warnings.push(args.map(String).join(' '));
  const { Texture } = await load('three', 'build/three.module.js');
  const { GLTFLoader } = await load('three', 'examples/jsm/loaders/GLTFLoader.js');
  const { VRMLoaderPlugin, VRMHumanBoneList } = await load('@pixiv/three-vrm', 'lib/three-vrm.module.js');
  const bytes = fs.readFileSync(file);
  const data = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  const loader = new GLTFLoader();
  // Node has no image decoder: every texture is a blank one (the humanoid is what is checked).
  loader.register(() => ({ name: 'blank_textures', loadTexture: async () => new Texture() }));
  loader.register((parser) => new VRMLoaderPlugin(parser));
  const gltf = await new Promise((resolve, reject) => loader.parse(data, '', resolve, reject));
  const vrm = gltf.userData.vrm;
  if (!vrm) {
    console.log(JSON.stringify({ meta: null, bones: {}, warnings }));
    return 1;
  }
  vrm.scene.updateMatrixWorld(true);
  const bones = {};
  for (const name of VRMHumanBoneList) {
    const raw = vrm.humanoid.getRawBoneNode(name);
    if (!raw) continue;
    const p = raw.getWorldPosition(raw.position.clone());
    bones[name] = {
      raw: raw.name,
      normalized: vrm.humanoid.getNormalizedBoneNode(name) != null,
      position: [p.x, p.y, p.z],
      rotation: raw.quaternion.toArray(),
    };
  }
  const meta = vrm.meta ? { ...vrm.meta } : null;
  console.log(JSON.stringify({ meta, bones, warnings }));
  return 0;
}

main(process.argv[2]).then(
  (code) => process.exit(code),
  (err) => {
    console.error(err && err.stack ? err.stack : err);
    process.exit(2);
  },
);
