"""Developer tooling of the source tree, run as ``python3 -m tools.NAME`` from its root.

Not installed with the package (pyproject.toml packages ``dragfit*`` only): these scripts write
the repository's own files (the compact CFD data, the demo's expected numbers, docs/results.md, README.md).
"""
