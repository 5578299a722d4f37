"""inferctl.cli: the ``inferctl`` command (``run``, ``config``, ``twin``).

The entry point is :func:`inferctl.cli.main.main` (``python -m inferctl.cli.main``); it is not
re-exported here, where its name would shadow the module ``inferctl.cli.main``.
"""

__all__: list[str] = []
