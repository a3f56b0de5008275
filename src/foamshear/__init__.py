"""foamshear: rheology of 2D model foams under oscillatory planar shear."""

__version__ = "0.1.0"

__all__ = ["__version__"]
