"""The command line ``sleigh``: :func:`main`, the shared options (:mod:`sleigh.cli.options`)
and one module per command group. Thin over the API; see docs/architecture.md."""

from sleigh.cli.app import main

__all__ = ["main"]
