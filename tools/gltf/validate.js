#!/usr/bin/env node
// Validates .glb files with the Khronos glTF validator (npm package gltf-validator).
//   node tools/gltf/validate.js A.glb [B.glb ...]
// Prints each file's counts and every issue (errors, warnings, infos, hints); exits 1 when a
// file has an error or a warning, 0 otherwise.
'use strict';
const fs = require('fs');
const path = require('path');
const validator = require('gltf-validator');

const kSeverity = ['error', 'warning', 'info', 'hint'];

async function check(file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0, // all of them
  });
  const i = report.issues;
  const info = report.info || {};
  console.log(
    `[ gltf-validator ${report.validatorVersion} ] ${file}: ${i.numErrors} errors, ` +
      `${i.numWarnings} warnings, ${i.numInfos} infos, ${i.numHints} hints; ` +
      `${info.animationCount} animation(s), ${info.totalVertexCount} vertices, ` +
      `${info.totalTriangleCount} triangles, max ${info.maxInfluences} influence(s)`);
  for (const m of i.messages)
    console.log(`  ${kSeverity[m.severity]} ${m.code} ${m.pointer || ''}: ${m.message}`);
  return i.numErrors === 0 && i.numWarnings === 0;
}

(async () => {
  const files = process.argv.slice(2);
  if (files.length === 0) {
    console.error('usage: node validate.js A.glb [B.glb ...]');
    process.exit(2);
  }
  let ok = true;
  for (const f of files) ok = (await check(f)) && ok;
  process.exit(ok ? 0 : 1);
})().catch((e) => {
  console.error(`error: ${e && e.message ? e.message : e}`);
  process.exit(1);
});
