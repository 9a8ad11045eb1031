#!/usr/bin/env node
// SPDX-License-Identifier: MIT
// Runs the Khronos glTF Validator (tools/node_modules/gltf-validator, pinned in package.json) on
// one .gltf/.glb file: prints the issue counts and every message, one per line, and exits 1 when
// the report has errors, 2 when the file cannot be read or validated at all, else 0.
// Usage: node tools/validate_gltf.mjs FILE [--json]
import { readFile } from 'node:fs/promises';
import { createRequire } from 'node:module';
import path from 'node:path';

const require = createRequire(import.meta.url);
const validator = require('gltf-validator');

const args = process.argv.slice(2);
const file = args.find((a) => !a.startsWith('--'));
if (!file) {
  console.error('usage: node tools/validate_gltf.mjs FILE [--json]');
  process.exit(2);
}
const severities = ['error', 'warning', 'info', 'hint'];
try {
  const bytes = new Uint8Array(await readFile(file));
  const dir = path.dirname(path.resolve(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0,  // all of them
    externalResourceFunction: async (uri) => new Uint8Array(await readFile(path.resolve(dir, decodeURIComponent(uri)))),
  });
  if (args.includes('--json')) {
    console.log(JSON.stringify(report, null, 2));
  } else {
    const i = report.issues;
    console.log(`${file}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos, ${i.numHints} hints`);
    for (const m of i.messages) console.log(`${severities[m.severity] ?? m.severity}: ${m.code}: ${m.message} (${m.pointer ?? ''})`);
  }
  process.exit(report.issues.numErrors > 0 ? 1 : 0);
} catch (e) {
  console.error(`error: ${file}: ${e}`);
  process.exit(2);
}
