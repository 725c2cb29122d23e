# The documentation site: MkDocs with the Material theme, mkdocstrings (Python handler) for the
# API reference and mkdocs-jupyter for the notebooks. `make docs` builds it into site/ offline,
# warnings as errors; docs/hooks.py generates the parts that come from the project's own data.
site_name: forcedist
site_description: Tendon force distribution for tendon-driven robot hands with nonlinear springs
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: true

theme:
  name: material
  font: false  # the system fonts: the site loads nothing from outside
  features:
    - navigation.sections
    - navigation.top
    - search.highlight
    - content.code.copy

hooks:
  - docs/hooks.py

plugins:
  - search
  - mkdocs-jupyter:
      include: ["*.ipynb"]
      execute: true
      include_requirejs: false
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            heading_level: 3
            members_order: source
            merge_init_into_class: true

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

exclude_docs: |
  hooks.py

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Your own hand:
      - Overview: your-own-hand.md
      - "Example: a finger whose tendons wrap": examples/wrapped-finger.md
  - Solvers and guarantees: solvers.md
  - Multimodality and certificates: multimodality.md
  - The benchmark:
      - Overview: benchmark.md
      - "Report: random suite": results/random/report.md
      - "Report: trajectory suite": results/trajectory/report.md
      - "Report: stress suite": results/stress/report.md
      - "Report: multimodal suite": results/multimodal/report.md
      - "Atlas: awiwi-index": results/atlas/awiwi-index/atlas.md
      - "Atlas: awiwi-thumb": results/atlas/awiwi-thumb/atlas.md
  - C export and firmware: codegen.md
  - Control around the distribution:
      - Overview: control.md
      - "Metrics: stiffness correction": results/simulations/stiffness/metrics.md
      - "Metrics: friction observer": results/simulations/observer/metrics.md
      - "Metrics: tendon force control": results/simulations/tendon/metrics.md
      - "Metrics: the cascade": results/simulations/cascade/metrics.md
      - "Metrics: closed loop": results/simulations/closed-loop/metrics.md
      - "Metrics: the cascade, mjcf-finger": results/simulations/cascade/mjcf-finger/metrics.md
      - "Metrics: the cascade, mjcf-thumb": results/simulations/cascade/mjcf-thumb/metrics.md
      - "Metrics: closed loop, mjcf-finger": results/simulations/closed-loop/mjcf-finger/metrics.md
      - "Metrics: closed loop, mjcf-wrapped-finger": results/simulations/closed-loop/mjcf-wrapped-finger/metrics.md
      - "Metrics: closed loop, MyoSuite finger": results/simulations/closed-loop/myofinger/metrics.md
  - Errata of the source: errata.md
  - Conventions and layout: conventions.md
  - Reference:
      - CLI: cli.md
      - Python API: api.md
  - Notebooks:
      - About the notebooks: notebooks/index.md
      - Formulations: notebooks/01_formulations.ipynb
      - Solver comparison: notebooks/02_solver_comparison.ipynb
      - Your own hand: notebooks/03_your_own_hand.ipynb
      - Control cascade: notebooks/04_control_cascade.ipynb
