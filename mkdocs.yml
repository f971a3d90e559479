# The documentation site: `make docs` builds it into site/ (mkdocs --strict: a warning fails).
# The pages are the repository's own Markdown where it lies (README.md as the home page,
# docs/*.md, benchmarks/README.md): docs/site_hooks.py places each at its repository path, so
# the links that work on the repository (`docs/robots.md` from README.md) work in the site too.
# The API pages (docs/api/) are written by mkdocstrings from the docstrings (NumPy style).
site_name: stiffmap
site_description: Cartesian stiffness maps of industrial robots along toolpaths
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  font: false  # the system fonts: the site works offline
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - docs/site_hooks.py
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - docs/griffe_roles.py:SphinxRoles
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            heading_level: 2
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            show_if_no_docstring: true
            show_attribute_values: false  # INDICES's value is a page of code; its docstring tells
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: README.md
  - Guides:
      - Robots: docs/robots.md
      - G-code paths: docs/gcode.md
      - Identification: docs/identify.md
      - Dynamics: docs/dynamics.md
      - Cluster: docs/cluster.md
      - Reliability: docs/reliability.md
      - Architecture: docs/architecture.md
      - Benchmarks: benchmarks/README.md
  - API:
      - stiffmap: docs/api/index.md
