"""``python -m pipeline`` = the ``seamplan`` command."""

from pipeline.cli import main

main()
