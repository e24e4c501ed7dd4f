// The Khronos glTF-Validator on files: node validate_gltf.js VALIDATOR_DIR FILE...
// Prints one JSON line per file: {"file", "errors", "warnings", "messages": [first few issues]}.
const path = require("path");
const fs = require("fs");
const validator = require(path.join(process.argv[2], "gltf-validator"));

async function main() {
  for (const file of process.argv.slice(3)) {
    const data = new Uint8Array(fs.readFileSync(file));
    const report = await validator.validateBytes(data, {
      uri: file,
      externalResourceFunction: (uri) => Promise.reject(new Error(`no external resource: ${uri}`)),
    });
    const issues = report.issues;
    const messages = issues.messages.filter((m) => m.severity <= 1).slice(0, 5)
      .map((m) => `${m.code} ${m.pointer || ""}: ${m.message}`);
    console.log(JSON.stringify({ file, errors: issues.numErrors, warnings: issues.numWarnings, messages }));
  }
}

main().catch((e) => { console.error(e); process.exit(1); });
