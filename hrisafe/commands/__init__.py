"""One module per ``hrisafe`` subcommand.

Each module defines ``NAME``, ``HELP``, ``add_arguments(parser)`` and ``run(args) -> int``.
Modules are imported only when their command runs, so ``hrisafe --help`` stays fast.
"""
