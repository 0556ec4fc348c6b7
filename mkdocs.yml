site_name: sgnav
site_description: Robot navigation in dense crowds with subgoal-guided hierarchical deep RL (SG-HDRL) on TorchRL
repo_name: sgnav
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The environment: environment.md
  - Training: training.md
  - Evaluation metrics: metrics.md
  - Reproduction report:
      - Overview: results/index.md
      - Table 1: results/table1.md
      - Table 1 under the paper's conditions: results/paper-trained.md
      - CrowdNav-trained, tested under the paper's: results/crowdnav-trained-paper.md
      - Across conditions: results/cross.md
      - Table 2 (generalisation): results/table2.md
      - Table 2 under the paper's conditions: results/table2-paper.md
      - Other scenes (zero-shot): results/scenarios.md
      - Reading the obstacles: results/obstacles.md
      - Limited sensing (zero-shot): results/sensing.md
      - Robot kinematics: results/kinematics.md
      - The training runs: results/runs.md
  - Benchmarks: benchmarks.md
  - Real cars:
      - The Zenoh bridge: cars/bridge.md
      - Deploying a fleet: cars/deployment.md
      - The ground station: cars/gcs.md
      - Software in the loop and faults: cars/sil.md
  - Reference:
      - Configuration: reference/configuration.md
      - API: reference/api.md
  - Development: development.md
extra_css:
  - stylesheets/extra.css
hooks:
  - docs/hooks/generated.py
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            show_source: false
            show_root_heading: true
            members_order: source
            docstring_style: google
            filters: ["!^_"]
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
