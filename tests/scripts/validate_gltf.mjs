#!/usr/bin/env node
// Validates glTF/glb files with the Khronos glTF validator (npm package gltf-validator,
// installed into tools/ by scripts/setup.sh). Prints one summary line per file and exits 1
// if any file has errors (or, with --no-warnings, warnings).
// usage: node validate_gltf.mjs [--no-warnings] [--json] FILE...
import { createRequire } from 'module';
import { readFileSync } from 'fs';
import path from 'path';
import { fileURLToPath } from 'url';

const here = path.dirname(fileURLToPath(import.meta.url));
const require = createRequire(path.join(here, '..', '..', 'tools', 'package.json'));
let validator;
try {
  validator = require('gltf-validator');
} catch (e) {
  console.error('validate_gltf: gltf-validator is not installed (run scripts/setup.sh)');
  process.exit(2);
}

const args = process.argv.slice(2);
const noWarnings = args.includes('--no-warnings');
const asJson = args.includes('--json');
const files = args.filter((a) => !a.startsWith('--'));
if (files.length === 0) {
  console.error('usage: validate_gltf.mjs [--no-warnings] [--json] FILE...');
  process.exit(2);
}
let failed = false;
for (const f of files) {
  const data = new Uint8Array(readFileSync(f));
  const report = await validator.validateBytes(data, {
    uri: path.basename(f),
    maxIssues: 50,
    externalResourceFunction: (uri) =>
      Promise.resolve(new Uint8Array(readFileSync(path.join(path.dirname(f), decodeURIComponent(uri))))),
  });
  const n = report.issues;
  const bad = n.numErrors > 0 || (noWarnings && n.numWarnings > 0);
  failed ||= bad;
  if (asJson) {
    console.log(JSON.stringify({ file: f, errors: n.numErrors, warnings: n.numWarnings, infos: n.numInfos, messages: n.messages }));
  } else {
    console.log(`${bad ? 'FAIL' : 'ok'} ${f}: ${n.numErrors} errors, ${n.numWarnings} warnings, ${n.numInfos} infos`);
    for (const m of n.messages.filter((m) => m.severity === 0 || (noWarnings && m.severity === 1)).slice(0, 10)) {
      console.log(`  ${m.severity === 0 ? 'error' : 'warning'} ${m.code} ${m.pointer ?? ''}: ${m.message}`);
    }
  }
}
process.exit(failed ? 1 : 0);
