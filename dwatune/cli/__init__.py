"""The ``dwatune`` command line: one module per command, joined in :mod:`dwatune.cli.app`."""
