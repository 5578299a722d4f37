"""Packaged configuration files (the default TOML of the thesis setup)."""
