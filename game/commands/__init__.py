"""Subcommands of `terra`: each module here has `register(subparsers)`.

A module registers one or more subcommands; each subcommand's handler is set
with `parser.set_defaults(func=handler)` and returns an exit status.
"""
