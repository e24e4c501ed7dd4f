// Build the studio's page into charli/studio/static/: app.js (one bundle, no eval) with its source map
// app.js.map, app.css, index.html. The output depends only on the sources and package-lock.json, so CI
// checks that the committed static/ is what this makes (tests/studio/test_frontend.py).
import { build } from "esbuild";
import { copyFileSync, mkdirSync } from "node:fs";

const out = new URL("../charli/studio/static/", import.meta.url).pathname;
mkdirSync(out, { recursive: true });
await build({
  entryPoints: ["src/main.js"],
  bundle: true,
  minify: process.env.DEBUG ? false : true,
  format: "iife",
  target: ["es2020"],
  legalComments: "eof",
  sourcemap: true,
  outfile: out + "app.js",
  logLevel: "info",
});
copyFileSync("style.css", out + "app.css");
copyFileSync("index.html", out + "index.html");
copyFileSync("favicon.svg", out + "favicon.svg");
