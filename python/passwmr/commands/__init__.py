"""Subcommands of the `passwmr` command line, one module each (see passwmr.cli)."""
