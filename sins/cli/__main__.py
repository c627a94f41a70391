"""``python -m sins.cli …``: the same as ``sins …``."""

from sins.cli.app import main

main()
