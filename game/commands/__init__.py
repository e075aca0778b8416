"""Subcommands of `terra`: each module here has `register(subparsers)`.

A module registers one or more subcommands; each subcommand's handler is set
with `parser.set_defaults(func=handler)` and returns an exit status.

Every module here is imported to build the parser, so a handler imports what it needs
when it runs: `terra --help` and each command load only their own dependencies, and a
command that needs no water, GPU or cluster never imports pyopencl, moderngl or dask.
"""
