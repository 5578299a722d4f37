"""The package version (its own module, so that submodules never import the package facade)."""

__all__ = ["__version__"]

__version__ = "0.1.0"
