# The documentation site: `pip install ".[docs]" && mkdocs build --strict` writes it to site/.
# tests/slow/test_docs.py builds it the same way (notebooks executed in quick mode,
# AUVFUNNEL_QUICK=1). Equations: pymdownx.arithmatex (generic) wraps the pages' $...$ and $$...$$
# for MathJax 3, configured by docs/javascripts/mathjax.js (which also typesets the $...$ that
# mkdocs-jupyter leaves in the notebooks' markdown cells) and loaded by the reader's browser.
site_name: auvfunnel
site_description: >-
  6-DOF AUV closed loops with prescribed-performance (funnel) adaptive controllers: the NFRLC of
  Elhaki et al. (IEEE Access 9, 2021) and its baselines, in C++ with Python bindings.
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - toc.follow
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
      accent: cyan

hooks:
  - tools/mkdocs_hooks.py

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences

extra_javascript:
  - javascripts/mathjax.js
  - https://unpkg.com/mathjax@3.2.2/es5/tex-mml-chtml.js

plugins:
  - search
  - mkdocs-jupyter:
      include: ["*.ipynb"]
      execute: false          # tools/mkdocs_hooks.py executes them (quick mode) before this
      allow_errors: false
      include_source: true
      cache: false
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            docstring_style: sphinx
            show_root_heading: true
            show_root_full_path: false
            show_source: false
            show_signature_annotations: false
            separate_signature: true
            members_order: source
            filters: public
            heading_level: 2
            show_if_no_docstring: true
            inherited_members: false

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Model specification: spec.md
  - User guide:
      - Scenarios and TOML files: guide/scenarios.md
      - Controllers and their parameters: guide/controllers.md
      - Your own controller: guide/own-controller.md
      - The digital loop (control rate, delay): digital.md
      - The Gymnasium environment: gym.md
      - Vehicle, environment and trajectories: guide/vehicles.md
      - Real vehicles, thrusters and allocation: vehicles.md
      - Sensors and the navigation filter: navigation.md
      - Co-simulation (FMI 2.0 FMUs): fmi.md
      - Benchmark suites and the scoreboard: bench.md
      - The field's controllers (LC-PPC, funnel, backstepping): controllers.md
      - Metrics: guide/metrics.md
      - Comparisons, sweeps, uncertainty, Dask: guide/comparisons.md
      - Monte Carlo in SIMD lanes (batches): guide/batches.md
      - Command line: guide/cli.md
      - Plots: guide/plots.md
  - Examples:
      - Scenario 1 (Figure 4): notebooks/01_scenario1.ipynb
      - Scenario 2 (Figure 5): notebooks/02_scenario2.ipynb
      - Comparing the controllers: notebooks/03_compare_controllers.ipynb
      - Tuning: notebooks/04_tuning.ipynb
      - Your own vehicle: notebooks/05_your_own_vehicle.ipynb
      - Monte Carlo: notebooks/06_monte_carlo.ipynb
      - Digital control: notebooks/07_digital_control.ipynb
      - Your own controller: notebooks/08_your_own_controller.ipynb
      - Real vehicles (thrusters): notebooks/09_real_vehicles.ipynb
      - Gymnasium: notebooks/10_gymnasium.ipynb
      - Chatter, step by step (notebook): notebooks/11_chatter.ipynb
      - Sensors and the navigation filter: notebooks/12_navigation.ipynb
      - The field's controllers, tuned: notebooks/13_field_controllers.ipynb
  - Scoreboard (core-v1): bench/scoreboard.md
  - Scoreboard (quick-v1, with the NMPC): bench/quick-v1/scoreboard.md
  - Reproduction of the paper: reproduction.md
  - Why the NFRLC chatters: chatter.md
  - Reliability: reliability.md
  - Performance: performance.md
  - Architecture: architecture.md
  - API reference:
      - api/index.md
      - Running and results: api/simulation.md
      - Scenarios: api/scenarios.md
      - Controller parameters and components: api/controllers.md
      - Controllers (interface, built-in laws, your own): api/controller-interface.md
      - Gymnasium envs and external driving: api/gym.md
      - Vehicle, environment, trajectories: api/plant.md
      - Metrics: api/metrics.md
      - Comparisons and the paper report: api/comparison.md
      - Sweeps and uncertainty: api/sweep.md
      - Co-simulation (FMI 2.0): api/fmi.md
      - Benchmark suites: api/bench.md
      - Chatter (ablations, settings search): api/chatter.md
      - Plots: api/plotting.md
      - Command line: api/cli.md
      - NumPy reference (oracle): api/reference.md
