// Tokenise files with the extension's TextMate grammar, as VS Code does (vscode-textmate on the
// Oniguruma regular expressions of vscode-oniguruma), and print every token with its scopes as JSON:
//   node test/tokenize.mjs FILE...   ->   [{file, lines: [[{start, end, scopes}], ...]}]
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
import { fileURLToPath } from "node:url";
import path from "node:path";

const require = createRequire(import.meta.url);
const textmate = require("vscode-textmate");
const oniguruma = require("vscode-oniguruma");
const here = path.dirname(fileURLToPath(import.meta.url));

const wasm = readFileSync(require.resolve("vscode-oniguruma/release/onig.wasm")).buffer;
await oniguruma.loadWASM(wasm);
const registry = new textmate.Registry({
  onigLib: Promise.resolve({
    createOnigScanner: (patterns) => new oniguruma.OnigScanner(patterns),
    createOnigString: (s) => new oniguruma.OnigString(s),
  }),
  loadGrammar: async (scopeName) => {
    if (scopeName !== "source.charli") return null;
    const file = path.join(here, "..", "syntaxes", "charli.tmLanguage.json");
    return textmate.parseRawGrammar(readFileSync(file, "utf8"), file);
  },
});
const grammar = await registry.loadGrammar("source.charli");
const out = [];
for (const file of process.argv.slice(2)) {
  let state = textmate.INITIAL;
  const lines = [];
  for (const line of readFileSync(file, "utf8").split("\n")) {
    const r = grammar.tokenizeLine(line, state);
    lines.push(r.tokens.map((t) => ({ start: t.startIndex, end: t.endIndex, scopes: t.scopes })));
    state = r.ruleStack;
  }
  out.push({ file, lines });
}
process.stdout.write(JSON.stringify(out));
