"""``python -m dwatune``: the same as the ``dwatune`` command."""

from dwatune.cli.app import main

main()
