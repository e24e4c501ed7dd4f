#!/usr/bin/env bash
# Build charli.vsix: the grammar regenerated from the lexer, the npm packages installed from the lock file,
# then @vscode/vsce packages the extension (with its runtime dependency, vscode-languageclient).
set -euo pipefail
cd "$(dirname "$0")"
ROOT=$(cd ../.. && pwd)
PY=${PYTHON:-$ROOT/.venv/bin/python}
(cd "$ROOT" && "$PY" -m charli.reference.grammar --check)
npm ci --no-audit --no-fund
npx vsce package --allow-missing-repository --skip-license -o charli.vsix
echo "wrote editors/vscode/charli.vsix"
