#!/usr/bin/env node
// slicerig's own glTF check, used by the tests when ../shared (and its evaluator) is absent.
//
//   node tools/validate_gltf.js FILE.glb [FILE.gltf ...]
//
// Runs the Khronos validator (npm package gltf-validator, installed in tools/node by
// tools/setup-test-env.sh) on each file's bytes and prints, per file, one JSON object on
// its own line: {file, errors, warnings, infos, messages}, where messages lists the
// errors and warnings as "CODE pointer: text". Exit status: 0 when every file is clean,
// 1 when any file has an error or a warning, 2 when a file could not be read or checked.
'use strict';

const fs = require('fs');
const path = require('path');

function loadValidator() {
  // Look next to this script first (tools/node), then in the caller's folder.
  const where = [path.join(__dirname, 'node'), process.cwd()];
  return require(require.resolve('gltf-validator', { paths: where }));
}

async function checkOne(validator, file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const report = await validator.validateBytes(bytes, {
    maxIssues: 500,
    // Only the file itself is checked: external resources are reported, not fetched.
    externalResourceFunction: () => Promise.reject(new Error('external resources are not loaded')),
  });
  const { numErrors, numWarnings, numInfos, messages } = report.issues;
  const serious = messages
    .filter((m) => m.severity === 0 || m.severity === 1)
    .slice(0, 20)
    .map((m) => `${m.code} ${m.pointer || ''}: ${m.message}`);
  return { file: path.basename(file), errors: numErrors, warnings: numWarnings, infos: numInfos, messages: serious };
}

async function main(files) {
  if (files.length === 0) {
    console.error('usage: node validate_gltf.js FILE...');
    return 2;
  }
  const validator = loadValidator();
  let status = 0;
  for (const file of files) {
    let row;
    try {
      row = await checkOne(validator, file);
    } catch (err) {
      console.error(`${file}: ${err && err.message ? err.message : err}`);
      status = 2;
      continue;
    }
    console.log(JSON.stringify(row));
    if ((row.errors || row.warnings) && status === 0) status = 1;
  }
  return status;
}

main(process.argv.slice(2)).then(
  (code) => process.exit(code),
  (err) => {
    console.error(err);
    process.exit(2);
  },
);
