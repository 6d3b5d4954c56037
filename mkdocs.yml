site_name: swarmsearch
site_description: Cooperative search by chaotic mobile robots
theme:
  name: material
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
extra_javascript:
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
nav:
  - Home: index.md
  - Model:
      - Oscillators: oscillators.md
      - Mirror mapping: mirror-mapping.md
      - Targets and search: targets.md
      - Communication and coupling: communication.md
  - Guide:
      - Scenario format: scenario-format.md
      - Simulator: simulator.md
