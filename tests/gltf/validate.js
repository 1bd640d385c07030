// Validates binary glTF files with the Khronos glTF validator and prints one JSON array of the reports.
//   node validate.js NODE_MODULES FILE.glb...
// NODE_MODULES: the folder that holds the gltf-validator package.
"use strict";
const fs = require("fs");
const path = require("path");

const [modules, ...files] = process.argv.slice(2);
if (!modules || files.length === 0) {
  console.error("usage: node validate.js NODE_MODULES FILE.glb...");
  process.exit(2);
}
const validator = require(path.resolve(modules, "gltf-validator"));

async function main() {
  const reports = [];
  for (const file of files) {
    const bytes = new Uint8Array(fs.readFileSync(file));
    const report = await validator.validateBytes(bytes, {uri: path.basename(file), maxIssues: 100});
    reports.push({file, issues: report.issues, info: report.info});
  }
  process.stdout.write(JSON.stringify(reports));
}
main().catch((error) => {
  console.error(String(error));
  process.exit(1);
});
