"""inferctl.config: the default configuration (``default.toml``, read by :mod:`inferctl.pipeline.config`)."""

__all__: list[str] = []
