site_name: jaxgear
site_description: Differentiable dynamics of planetary gear stages with a flexible ring gear (JAX)
repo_name: jaxgear
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Getting started: getting_started.md
  - Concepts: concepts.md
  - Design files: design_files.md
  - Parameters: parameters.md
  - Command line: cli.md
  - The flexible ring: ring.md
  - Notebooks:
      - Mesh stiffness: notebooks/01_mesh_stiffness.ipynb
      - The flexible ring: notebooks/02_flexible_ring.ipynb
      - Load sharing: notebooks/03_load_sharing.ipynb
      - Gradients and sweeps: notebooks/04_gradients_and_sweeps.ipynb
      - Design optimisation: notebooks/05_design_optimisation.ipynb
      - Sleeve design: notebooks/06_sleeve_design.ipynb
  - Validation: validation.md
  - Benchmarks: benchmarks.md
  - API reference: api.md
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences
  - pymdownx.highlight
extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
plugins:
  - search
  - mkdocs-jupyter:
      execute: false
      include: ["notebooks/*.ipynb"]
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            heading_level: 3
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: false
exclude_docs: |
  generate_tables.py
  make_figures.py
  make_notebooks.py
