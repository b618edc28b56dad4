# The documentation site: pip install ".[docs]" && mkdocs build   (the site lands in site/)
site_name: passwmr
site_description: Monte Carlo study of the passivity-based switching control of wheeled mobile robots
docs_dir: docs
site_dir: site
theme: readthedocs
nav:
  - Home: index.md
  - Quickstart: quickstart.md
  - What a run computes: semantics.md
  - Falsification: falsification.md
  - Data dictionary: columns.md
  - Sweeps: sweeps.md
  - Presets: presets.md
  - Teams: team.md
  - Dask: dask.md
  - API:
      - Simulation: api/simulate.md
      - Sweeps: api/sweep.md
      - Plots: api/plot.md
      - Presets: api/presets.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [python]
          options:
            docstring_style: numpy
            force_inspection: true   # the live objects: passwmr/__init__.py sets the full docstrings
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
markdown_extensions:
  - toc:
      permalink: true
validation:
  links:
    not_found: info   # the docs also link to the repository's code, outside the site
    unrecognized_links: info
