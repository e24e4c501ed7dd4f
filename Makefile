# Two commands: `make demo` and `make test`. Each sets up .venv when it is missing.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test clean studio-assets notebook-assets docs

# the venv's own pip (Python 3.11's is 23.2) installs an editable pyproject project; upgrading it first
# asked the index and cost minutes where the index is slow. --no-compile: each module is compiled when
# it is first imported rather than all of every dependency at install (half of the install's time)
$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

# stamp files: reinstall when pyproject.toml changes
$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet --no-compile -e .
	touch $@

$(VENV)/.dev-installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet --no-compile -e '.[dev]'
	touch $(VENV)/.installed $@

demo: $(VENV)/.installed
	$(BIN)/python -m charli.demo

# the page's packages (frontend/node_modules) for its unit tests and the check of the built page, where
# npm is there (without it those tests are skipped, with the reason)
NPM := $(shell command -v npm)
frontend/node_modules/.package-lock.json: frontend/package-lock.json
	cd frontend && npm ci --no-audit --no-fund

test: $(VENV)/.dev-installed $(if $(NPM),frontend/node_modules/.package-lock.json)
	$(BIN)/python -m pytest

# the docs site (MkDocs Material) into site/; the reference pages are made from the registries
docs: $(VENV)/.dev-installed
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

clean:
	rm -rf $(VENV) out site .pytest_cache .hypothesis

# the studio's page (charli/studio/static/, committed): bundled from npm packages (three, CodeMirror)
studio-assets:
	cd frontend && npm ci && npm run build

# the Jupyter widget's front end (charli/notebook/static/, committed): the studio's viewport and timeline
notebook-assets:
	cd frontend && npm ci && node build-notebook.mjs
