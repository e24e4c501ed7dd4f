#!/usr/bin/env bash
# Build charli.vsix: the grammar regenerated from the lexer, the npm packages installed from the lock file,
# then @vscode/vsce packages the extension (with its runtime dependency, vscode-languageclient).
set -euo pipefail
cd "$(dirname "$0")"
ROOT=$(cd ../.. && pwd)
PY=${PYTHON:-$ROOT/.venv/bin/python}
(cd "$ROOT" && "$PY" -m charli.reference.grammar --check)
# the packages of the lock file (npm ci), unless they are already installed from this very lock file
if [ ! -f node_modules/.package-lock.json ] || [ package-lock.json -nt node_modules/.package-lock.json ]; then
    npm ci --no-audit --no-fund
fi
npx vsce package --allow-missing-repository --skip-license -o charli.vsix
echo "wrote editors/vscode/charli.vsix"
