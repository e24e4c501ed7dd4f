// Build the Jupyter widget's front end into charli/notebook/static/widget.js (one ES module, as anywidget
// loads it) from src/notebook.js, which imports the studio's viewport and timeline.
import { build } from "esbuild";
import { copyFileSync, mkdirSync } from "node:fs";

const out = new URL("../charli/notebook/static/", import.meta.url).pathname;
mkdirSync(out, { recursive: true });
await build({
  entryPoints: ["src/notebook.js"],
  bundle: true,
  minify: process.env.DEBUG ? false : true,
  format: "esm",
  target: ["es2020"],
  legalComments: "eof",
  outfile: out + "widget.js",
  logLevel: "info",
});
copyFileSync("notebook.css", out + "widget.css");
