// Validates glTF files with the Khronos glTF-Validator (npm package gltf-validator).
// Usage: node tools/validate_gltf.js VALIDATOR_DIR FILE...
//   VALIDATOR_DIR is the folder holding node_modules/gltf-validator (tools/install_gltf_validator.sh).
// Prints one JSON line per file: {"file", "errors", "warnings", "infos", "hints", "messages": [first errors]}.
// Exit status: 0 when no file has an error, 1 when one has, 2 when the validator cannot be loaded.
'use strict';
const fs = require('fs');
const path = require('path');

const [validatorDir, ...files] = process.argv.slice(2);
let validator;
try {
  validator = require(path.resolve(validatorDir, 'node_modules', 'gltf-validator'));
} catch (e) {
  console.error(`validate_gltf.js: cannot load gltf-validator from ${validatorDir}: ${e.message}`);
  process.exit(2);
}

(async () => {
  let failed = false;
  for (const file of files) {
    const dir = path.dirname(file);
    try {
      const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
        uri: path.basename(file),
        maxIssues: 0,
        externalResourceFunction: (uri) =>
          new Promise((resolve, reject) => {
            fs.readFile(path.resolve(dir, decodeURIComponent(uri)), (err, data) => (err ? reject(err.toString()) : resolve(new Uint8Array(data))));
          }),
      });
      const i = report.issues;
      const errors = i.messages.filter((m) => m.severity === 0).slice(0, 10).map((m) => `${m.code} ${m.pointer || ''}: ${m.message}`);
      console.log(JSON.stringify({ file, errors: i.numErrors, warnings: i.numWarnings, infos: i.numInfos, hints: i.numHints, messages: errors }));
      if (i.numErrors > 0) failed = true;
    } catch (e) {
      console.log(JSON.stringify({ file, errors: 1, messages: [`validator failure: ${e}`] }));
      failed = true;
    }
  }
  process.exit(failed ? 1 : 0);
})();
