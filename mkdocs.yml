# The documentation site: `make docs` builds it into site/ with `mkdocs build --strict`
# (offline: no plugin fetches anything; theme fonts off, so no Google Fonts).
site_name: prfplan
site_description: Mobile-robot path planning with the Probability Recursive Function (PRF)
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  make_images.py
  hooks/

hooks:
  - docs/hooks/sphinx_roles.py

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorial (notebook): tutorial.md
  - Coordinates and map formats: coordinates.md
  - Scenarios: scenarios.md
  - Simulation: SIMULATION.md
  - Exports to ROS / Foxglove: exports.md
  - Playground (prfplan serve): PLAYGROUND.md
  - Batch on Dask: BATCH.md
  - Benchmarks: benchmarks.md
  - Architecture: ARCHITECTURE.md
  - Limits and safety: limits.md
  - API reference: api.md
  - Changelog: changelog.md

theme:
  name: material
  font: false
  features:
    - navigation.sections
    - content.code.copy

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            heading_level: 3
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            filters: ["!^_"]

validation:
  nav:
    omitted_files: warn
  links:
    not_found: warn
    anchors: warn
