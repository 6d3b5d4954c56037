site_name: swarmsearch
site_description: Cooperative search by chaotic mobile robots
theme:
  name: material
  font: false  # the system fonts: the theme would fetch Roboto from Google Fonts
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
hooks:
  # copies MathJax (the django-static-mathjax package, in the dev extra) into site/assets/mathjax
  - mkdocs_hooks.py
extra_javascript:
  # MathJax renders the arithmatex spans in the browser, from the site's own copy: the site reads offline.
  - assets/mathjax/tex-mml-chtml.js
nav:
  - Home: index.md
  - Model:
      - Model reference: model.md
      - Oscillators: oscillators.md
      - Mirror mapping: mirror-mapping.md
      - Targets and search: targets.md
      - Communication and coupling: communication.md
      - What coupling does: coupling.md
      - Robots with bodies: bodies.md
      - "Patrol: idleness and intruders": patrol.md
      - When chaos pays: when-chaos-pays.md
      - Learning intruders: intruders.md
  - Paper gallery: gallery/index.md
  - Guide:
      - Scenario format: scenario-format.md
      - Simulator: simulator.md
      - Replay page: replay.md
      - PettingZoo environment: environment.md
      - Vector environment: vector-env.md
      - "Learning: RL clients": learning.md
      - A learned baseline: learned-baseline.md
      - Benchmarks: benchmarks.md
      - Bench report page: bench-report.md
      - Running on a cluster: cluster.md
      - Chaotic search tuning: search-tuning.md
      - Performance: performance.md
      - Architecture: architecture.md
      - "Files, code and output": security.md
  - Contributing: contributing.md
