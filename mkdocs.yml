site_name: stickslip
site_description: Railway suspensions (and any linear structure) with dry friction -- true stick-slip, fast.
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
theme:
  name: material
  features:
    - navigation.sections
    - search.highlight
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
hooks:
  - docs/hooks/gallery.py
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
            show_signature_annotations: false
            members_order: source
            merge_init_into_class: true
            filters: ["!^_"]
nav:
  - Home: index.md
  - Guides:
      - The model and its conventions: design.md
      - Treatments, and when to use which: treatments.md
      - The exact solver: exact.md
      - Friction laws and identification: friction.md
      - Vehicles and load-dependent friction: vehicles.md
      - Track and ride: ride.md
      - Sweeps, Dask and reproducing the seed: study.md
      - Model and track files: model-files.md
  - Gallery:
      - gallery/index.md
      - gallery/seed_stick_slip.md
      - gallery/friction_laws.md
      - gallery/vehicle_hysteresis.md
  - API reference:
      - simulate and Result: api/simulate.md
      - Structures: api/model.md
      - Treatments: api/treatments.md
      - Excitations and track: api/track.md
      - Ride and damper figures: api/ride.md
      - Friction laws: api/friction.md
      - Sweeps: api/sweep.md
