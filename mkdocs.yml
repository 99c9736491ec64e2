site_name: rotchain
site_description: Steady shapes, stability and manipulation planning of a rotating chain with its bottom end fixed
docs_dir: docs
theme:
  name: readthedocs

# docs/ also holds the Griffe extension below and the script that draws the figures.
exclude_docs: |
  *.py

nav:
  - Home: index.md
  - The model: model.md
  - Architecture: architecture.md
  - Kinematics: kinematics.md
  - The lumped model: lumped.md
  - Stability: stability.md
  - The robot: robot.md
  - Simulation: simulation.md
  - Control: control.md
  - Planning: planning.md
  - The 3-D view: view.md
  - Distributed: distributed.md
  - The command line: command_line.md
  - Findings: findings.md
  - API reference: reference.md

markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            # The docstrings are numpy style, with reST roles and doctests that
            # docs/docstrings.py turns into Markdown; their warnings are off so that a
            # docstring being edited cannot break the build.
            docstring_style: numpy
            docstring_options:
              warnings: false
            extensions:
              - docs/docstrings.py
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 3
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: false
            show_if_no_docstring: false
            filters: ["!^_"]
