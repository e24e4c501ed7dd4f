// Build the studio's page into charli/studio/static/: app.js (one bundle, no eval) with its source map
// app.js.map, app.css, index.html. The output depends only on the sources and package-lock.json, wherever
// it is written (the map names its sources from frontend/, through its sourceRoot), so CI checks that the
// committed static/ is what this makes (tests/studio/test_frontend.py builds into CHARLI_STATIC_OUT).
import { build } from "esbuild";
import { copyFileSync, mkdirSync, writeFileSync } from "node:fs";
import { dirname, relative, resolve } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const home = resolve(here, "../charli/studio/static");          // where the page is served from
const out = resolve(process.env.CHARLI_STATIC_OUT || home);
mkdirSync(out, { recursive: true });
const result = await build({
  entryPoints: [resolve(here, "src/main.js")],
  bundle: true,
  minify: process.env.DEBUG ? false : true,
  format: "iife",
  target: ["es2020"],
  legalComments: "eof",
  sourcemap: true,
  outfile: resolve(out, "app.js"),
  write: false,
  logLevel: "info",
});
for (const file of result.outputFiles) {
  if (file.path.endsWith(".map")) {
    const map = JSON.parse(file.text);
    map.sources = map.sources.map((s) => relative(here, resolve(out, s)));
    map.sourceRoot = relative(home, here) + "/";
    writeFileSync(file.path, JSON.stringify(map));
  } else {
    writeFileSync(file.path, file.contents);
  }
}
copyFileSync(resolve(here, "style.css"), resolve(out, "app.css"));
copyFileSync(resolve(here, "index.html"), resolve(out, "index.html"));
copyFileSync(resolve(here, "favicon.svg"), resolve(out, "favicon.svg"));
