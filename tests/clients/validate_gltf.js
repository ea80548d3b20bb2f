// Khronos glTF-Validator over files genusmap wrote: one line per file with its error, warning and
// info counts (and the first messages); exit 1 when any file has an error or a warning.
// Usage: node validate_gltf.js FILE.glb [FILE.gltf ...]
'use strict';
const fs = require('fs');
const path = require('path');
const validator = require('gltf-validator');

async function main(files) {
  let failed = false;
  for (const file of files) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
      uri: path.basename(file),
      maxIssues: 100,
      // Images and buffers the file refers to by a relative URI, read beside it, so that a
      // reference to a missing file is an error.
      externalResourceFunction: (uri) => fs.promises.readFile(
          path.resolve(path.dirname(file), decodeURIComponent(uri))).then((b) => new Uint8Array(b)),
    });
    const { numErrors, numWarnings, numInfos, messages } = report.issues;
    console.log(`${file}: ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos` +
                (report.info && report.info.hasMorphTargets ? ', morph targets' : ''));
    for (const m of messages.filter((m) => m.severity <= 1).slice(0, 10))
      console.log(`  ${m.code} ${m.pointer || ''}: ${m.message}`);
    if (numErrors > 0 || numWarnings > 0) failed = true;
  }
  process.exit(failed ? 1 : 0);
}

main(process.argv.slice(2)).catch((e) => {
  console.error(`validate_gltf: ${e && e.message ? e.message : e}`);
  process.exit(2);
});
