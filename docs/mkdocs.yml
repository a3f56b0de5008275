# The documentation site of foamshear.  Build: `sh docs/build.sh` (or `mkdocs build --strict -f
# docs/mkdocs.yml`); `make test` builds it too (tests/unit/test_docs.py).  The API pages are
# generated at build time, one per public module (hook docs/gen_api.py, mkdocstrings); nothing is
# loaded from the network: no web fonts, no CDN scripts, math as MathML (docs/griffe_rst.py).
site_name: foamshear
site_description: Rheology of 2D model foams under oscillatory planar shear
docs_dir: pages
site_dir: ../site
use_directory_urls: false
strict: true

theme:
  name: readthedocs    # ships its fonts and scripts (Material's bundle loads Mermaid from a CDN)
  highlightjs: false   # it would load highlight.js from a CDN: Pygments colours the code instead
  collapse_navigation: true
  navigation_depth: 3

extra_css:
  - css/site.css       # written by docs/gen_api.py: Pygments colours, wrapping tables

hooks:
  - gen_api.py

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [../src]
          options:
            docstring_style: numpy
            extensions:
              - griffe_rst.py:RstToMarkdown
            show_source: false
            show_if_no_docstring: true
            show_root_heading: true
            show_root_full_path: true
            heading_level: 1
            members_order: source
            filters: public
            show_submodules: false
            merge_init_into_class: true
            separate_signature: true
            line_length: 100     # signatures longer than this are formatted (by ruff)
            show_signature_annotations: true
            signature_crossrefs: true
            docstring_section_style: table

markdown_extensions:
  - toc:
      permalink: true
  - admonition
  - tables
  - attr_list
  - md_in_html
  - pymdownx.highlight:
      use_pygments: true
  - pymdownx.superfences

nav:
  - Home: index.md
  - "Tutorial: from a packing to figure 12": tutorial.md
  - Reproducing the paper: reproduce.md
  - The command line: cli.md
  - "The phase study: what controls Δ(ω) and γ̇_c": study.md
  - "The γ̇ → 0 limit: quasistatic shear, jamming, γ̇_c": quasistatic.md
  - "Why the wall bins lead the drive, and where linearity ends": mechanism.md
  - How-to:
      - Use your own packing: howto/own-packing.md
      - Run a sweep on a cluster (SLURM): howto/cluster.md
      - Analyse a bubble-raft video: howto/raft-video.md
      - Run a large system on all cores: howto/large-systems.md
  - API reference: api/index.md   # filled in by docs/gen_api.py, one page per public module
