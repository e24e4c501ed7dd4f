# The docs site: `make docs` writes site/ (MkDocs Material). The reference pages are made from the
# registries at build time by docs/hooks.py, so they are never stale files.
site_name: Charli
site_description: An animation kernel and script language, after Chmilar's 1990 thesis.
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  *.py
  __pycache__/
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - search.highlight
    - content.code.copy
  palette:
    scheme: default
hooks:
  - docs/hooks.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.highlight
  - pymdownx.superfences
nav:
  - Home: index.md
  - The language: language.md
  - Reference:
      - reference/index.md
      - Primitives: reference/primitives.md
      - Transforms: reference/transforms.md
      - Attributes: reference/attributes.md
      - Operations: reference/operations.md
      - Conversions: reference/conversions.md
      - Interpolation functions: reference/interpolation-functions.md
      - Controllers: reference/controllers.md
      - Builtins: reference/builtins.md
      - Pseudo-variables: reference/pseudo-variables.md
  - Guides:
      - Motion control: motion.md
      - Models in, models out: models.md
      - "Soft objects: how blobs are polygonised": soft-objects.md
      - The studio: studio.md
      - Editors and the language server: editors.md
      - Jupyter: jupyter.md
      - The frame farm: farm.md
      - Renderers side by side: compare.md
      - Path tracers on the W3 frame: pbr.md
      - How fast the gl renderer draws W3: gl-speed.md
      - Bad input, limits and the fuzzer: robustness.md
  - Gallery: gallery.md
