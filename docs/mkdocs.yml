# Documentation of foamshear (MkDocs).  Build: sh docs/build.sh  (needs `pip install mkdocs`;
# the API pages are generated from the docstrings by docs/gen_api.py, no plugin needed).
site_name: foamshear
site_description: Rheology of 2D model foams under oscillatory planar shear
docs_dir: pages
site_dir: ../site
use_directory_urls: false
theme:
  name: readthedocs
markdown_extensions:
  - toc:
      permalink: true
  - admonition
  - tables
  - fenced_code
nav:
  - Home: index.md
  - "Tutorial: from a packing to figure 12": tutorial.md
  - Reproducing the paper: reproduce.md
  - How-to:
      - Use your own packing: howto/own-packing.md
      - Run a sweep on a cluster (SLURM): howto/cluster.md
      - Analyse a bubble-raft video: howto/raft-video.md
  - API reference:
      - foamshear.sweep: api/foamshear.sweep.md
      - foamshear.store: api/foamshear.store.md
      - foamshear.reproduce: api/foamshear.reproduce.md
      - foamshear.report: api/foamshear.report.md
      - foamshear.plotting.sweep: api/foamshear.plotting.sweep.md
      - foamshear.packing: api/foamshear.packing.md
      - foamshear.simulation: api/foamshear.simulation.md
      - foamshear.config: api/foamshear.config.md
      - foamshear.analysis: api/foamshear.analysis.md
      - foamshear.theory: api/foamshear.theory.md
      - foamshear.linear_response: api/foamshear.linear_response.md
      - foamshear.experiment: api/foamshear.experiment.md
