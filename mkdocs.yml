# The manual: `mkdocs build --strict` (tests/test_docs.py builds it in CI). Offline: no plugin
# fetches anything, and the theme loads no web fonts.
site_name: mi20
site_description: >-
  A collision-aware state estimator and team software for identical robot-soccer robots
  (MI20, FIRA MiroSoT)
docs_dir: docs
strict: true
exclude_docs: |
  *.py

theme:
  name: material
  font: false  # the system's fonts: no fetch from a font service
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - content.code.copy
    - search.highlight

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - docs/griffe_package_dirs.py:PackageDirs  # mi20.protocol, mi20.services
            docstring_style: numpy
            show_source: false
            members_order: source
            heading_level: 2
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            merge_init_into_class: true
            show_submodules: false

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:  # protocol/PROTOCOL.md and RADIO.md are included, not copied
      base_path: [!relative $config_dir]
      check_paths: true

validation:
  nav:
    omitted_files: info
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

nav:
  - Home: index.md
  - Using mi20:
      - Getting started: getting-started.md
      - Networked and LAN use: networked.md
      - The league's protocols: protocols.md
      - Camera health: cameras.md
      - Start rules and ids: start-rules.md
      - Latency compensation: latency.md
      - Recording and replay: recording.md
      - The field view: field-view.md
      - Configuration: configuration.md
  - Wire formats:
      - Wire messages: protocol/messages.md
      - Radio packets: protocol/radio.md
  - Design:
      - The paper's estimator: design/estimator.md
      - The frame loop: design/frame-loop.md
      - The contact solver: design/contact-solver.md
      - Filtering and trust: design/filtering-and-trust.md
      - Decisions and what chose them: design/decisions.md
  # Design notes: one line per docs/notes/<area>.md, the notes moved out of the docstrings
  - Design notes:
      - Contact physics: notes/collision.md
      - The estimator: notes/estimator.md
      - The ball among the robots: notes/ball.md
      - The ball's events (possession, kicks): notes/ball-events.md
      - The live run and the team: notes/runtime.md
      - The simulated field: notes/simulation.md
      - The evaluations: notes/evaluation.md
  - Measurements:
      - The simulated field: simulated-field.md
      - The evaluation: evaluation.md
      - Speed: speed.md
      - Soak and fuzzing: soak-and-fuzzing.md
  - Development: development.md
  - API reference:
      - reference/index.md
      - The vocabulary: reference/vocabulary.md
      - mi20.collision: reference/collision.md
      - mi20.estimator: reference/estimator.md
      - mi20.runtime: reference/runtime.md
      - mi20.team: reference/team.md
      - mi20.sim: reference/sim.md
      - mi20.evaluation: reference/evaluation.md
      - mi20.protocol: reference/protocol.md
      - mi20.services: reference/services.md
