site_name: dragfit
site_description: Per-segment fluid drag coefficients of octopus-like arms from CFD, and the swimming they predict
docs_dir: docs
site_dir: site
theme:
  name: mkdocs
strict: true
exclude_docs: |
  generate.py
  soft_arm_study.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - The model: model.md
  - CFD with OpenFOAM: cfd.md
  - Prescribed motions: prescribed-motions.md
  - Out of sample: held-out.md
  - The force model's protocol: force-model-protocol.md
  - Force files: formats.md
  - Coefficient table: coefficients.md
  - Use the table elsewhere: elsewhere.md
  - Data between the stages: data-model.md
  - Command line: cli.md
  - Bad input and limits: limits.md
  - Results on the bundled data: results.md
  - Notebooks:
      - notebooks.md
      - notebooks/01_arm_meshes.md
      - notebooks/02_cfd_to_coefficients.md
      - notebooks/03_swimming.md
markdown_extensions:
  - tables
  - toc:
      permalink: true
