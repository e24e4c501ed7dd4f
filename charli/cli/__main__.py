"""`python -m charli.cli`: the `charli` command."""

from . import main

main()
