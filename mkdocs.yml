site_name: flexdamp
site_description: Design, simulate and compare active vibration control of flexible structures
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
markdown_extensions:
  - admonition
  - tables
  - toc: {permalink: true}
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets: {base_path: ["."], check_paths: true}
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
nav:
  - Getting started: index.md
  - The study: study.md
  - Architecture: architecture.md
  - Theory: theory.md
  - Table 1 explained (calibration): calibration.md
  - Actuators as built (hardware limits): hardware.md
  - The study in three dimensions: three-d.md
  - The Mini-Mast bar by bar: truss.md
  - How-tos:
      - A new actuator: howto/new-actuator.md
      - A scenario file: howto/scenario.md
      - A sweep on Dask: howto/sweep-dask.md
      - Export to MATLAB / Octave and python-control: howto/export.md
      - Disturbances and frequency response: howto/frequency.md
  - The study's lost constants (parameters.md): reference/parameters.md
  - API reference: api.md
