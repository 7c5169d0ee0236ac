site_name: mtg_envs
site_description: Muscle torque generators for MuJoCo, Gymnasium and CasADi
repo_url: https://github.com/mtg-envs/mtg_envs
docs_dir: docs
site_dir: out/site
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
nav:
  - Home: index.md
  - Environments: environments.md
  - Gait data and models: gait-data.md
  - Your own data: your-own-data.md
  - Ground contact: contact.md
  - MTG physics: mtg-physics.md
  - Optimal control: optimal-control.md
  - MTG identification: identification.md
  - Reinforcement learning: rl.md
  - MuJoCo plugins and batched envs: plugin.md
  - Benchmark: benchmark.md
  - Design: design.md
  - API reference: api.md
  - Data and licences: data-licence.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: null
            show_source: false
            members_order: source
            show_root_heading: true
            heading_level: 3
