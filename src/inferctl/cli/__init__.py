"""inferctl.cli: the ``inferctl`` command (``run``, ``config``, ``twin``)."""

from inferctl.cli.main import main

__all__ = ["main"]
