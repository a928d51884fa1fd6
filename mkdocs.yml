site_name: hcsp
site_description: >-
  Hierarchical configuration-space task planning (Shapiro, CMU-CS-15-133, 2015):
  a reproduction with a web workbench
docs_dir: docs
strict: true

theme:
  name: material
  font: false          # no web fonts: the site builds and reads offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

# docs/reference/*.md are generated from the code at build time
hooks:
  - docs/hooks/reference.py

exclude_docs: |
  hooks/

validation:
  links:
    anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

nav:
  - Overview: index.md
  - Architecture: architecture.md
  - Workbench: workbench.md
  - Recording and replaying: recording.md
  - Manipulation domain: manipulation.md
  - Your own robot: robots.md
  - Plugins: plugins.md
  - Python API: python-api.md
  - Experiments:
      - Gate traversal: experiments/gates.md
      - MCTS cost per iteration: experiments/mcts-scaling.md
      - Pick and place: experiments/pick-and-place.md
      - Symbolic table rearrangement: experiments/table-rearrangement.md
      - Table clearing: experiments/table-clearing.md
      - Automata: experiments/automata.md
      - Interleaved execution: experiments/interleaved-execution.md
      - Parallel search: experiments/parallel-search.md
      - Recording overhead: experiments/recording-overhead.md
      - TAMP benchmark 2018: experiments/tamp-2018.md
  - Reference:
      - Scene files: reference/scene-files.md
      - Command line: reference/cli.md
