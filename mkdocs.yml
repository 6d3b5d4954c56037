site_name: swarmsearch
site_description: Cooperative search by chaotic mobile robots
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - attr_list
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences
extra_javascript:
  # MathJax renders the arithmatex spans in the browser; the build itself needs no network.
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
nav:
  - Home: index.md
  - Model:
      - Model reference: model.md
      - Oscillators: oscillators.md
      - Mirror mapping: mirror-mapping.md
      - Targets and search: targets.md
      - Communication and coupling: communication.md
  - Paper gallery: gallery/index.md
  - Guide:
      - Scenario format: scenario-format.md
      - Simulator: simulator.md
      - PettingZoo environment: environment.md
      - Vector environment: vector-env.md
      - Benchmarks: benchmarks.md
      - Chaotic search tuning: search-tuning.md
      - Performance: performance.md
      - Architecture: architecture.md
  - Contributing: contributing.md
