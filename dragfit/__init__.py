"""dragfit: per-segment fluid drag coefficients of segmented octopus-like arms from CFD,
and the swimming they predict (Sfakiotakis et al., ICRA 2012).

Data flow, one subpackage per stage::

    geometry -> cfd -> identify -> coefficients -> sim -> validate
"""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("dragfit")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0+unknown"
