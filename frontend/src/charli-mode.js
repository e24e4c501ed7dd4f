// Charli highlighting for CodeMirror: a stream tokenizer (DESIGN.md §2, lexical rules).
// The names a kernel knows (primitives, transforms, attributes, operations, functions) come from the
// server's registry, so plug-in types are highlighted too.
import { StreamLanguage, HighlightStyle, syntaxHighlighting } from "@codemirror/language";
import { tags as t } from "@lezer/highlight";

import keywordList from "./keywords.json";  // generated from the lexer's KEYWORDS (charli.reference.grammar)

const KEYWORDS = new Set(keywordList.keywords);
const NUMBER = /^(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?/;

// names: {primitives, transforms, attributes, operations, functions}, each a list of strings
export function charliLanguage(names = {}) {
  const kinds = new Map();
  for (const [kind, list] of Object.entries(names)) for (const n of list || []) if (!kinds.has(n)) kinds.set(n, kind);
  const style = { primitives: "typeName", transforms: "propertyName", attributes: "attributeName",
    operations: "macroName", functions: "function" };
  return StreamLanguage.define({
    name: "charli",
    startState: () => ({ comment: false, defName: false }),
    token(stream, state) {
      if (state.comment) {
        if (stream.skipTo("*/")) { stream.match("*/"); state.comment = false; } else stream.skipToEnd();
        return "comment";
      }
      if (stream.eatSpace()) return null;
      if (stream.match("//")) { stream.skipToEnd(); return "comment"; }
      if (stream.match("/*")) { state.comment = true; return "comment"; }
      if (stream.peek() === '"') {
        stream.next();
        let ch;
        while ((ch = stream.next()) != null) { if (ch === "\\") stream.next(); else if (ch === '"') break; }
        return "string";
      }
      if (stream.match(NUMBER)) return "number";
      const word = stream.match(/^[A-Za-z_][A-Za-z0-9_]*/);
      if (word) {
        const w = word[0];
        if (state.defName) { state.defName = false; return "definition"; }
        if (KEYWORDS.has(w)) { if (w === "def") state.defName = true; return "keyword"; }
        const kind = kinds.get(w);
        return kind ? style[kind] || "variableName" : "variableName";
      }
      const ch = stream.next();
      if ("<>{}()".includes(ch)) return "bracket";
      if (";,".includes(ch)) return "punctuation";
      return "operator";
    },
    // a `.` is part of a word (a number: no name has one), so double-clicking 0.5 selects all of it
    languageData: { commentTokens: { line: "//", block: { open: "/*", close: "*/" } }, wordChars: "." },
    tokenTable: { definition: t.definition(t.variableName), attributeName: t.attributeName, macroName: t.macroName,
      function: t.function(t.variableName) },
  });
}

export const charliHighlighting = syntaxHighlighting(HighlightStyle.define([
  { tag: t.keyword, color: "#7a3e9d", fontWeight: "600" },
  { tag: t.comment, color: "#7f8c8d", fontStyle: "italic" },
  { tag: t.number, color: "#b35900" },
  { tag: t.string, color: "#2e7d32" },
  { tag: t.typeName, color: "#1565c0", fontWeight: "600" },
  { tag: t.propertyName, color: "#00838f" },
  { tag: t.attributeName, color: "#ad1457" },
  { tag: t.macroName, color: "#6d4c41" },
  { tag: t.function(t.variableName), color: "#455a64" },
  { tag: t.definition(t.variableName), color: "#0d47a1", fontWeight: "700" },
  { tag: t.variableName, color: "#263238" },
  { tag: t.operator, color: "#555" },
]));
