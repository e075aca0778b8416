"""Example mods shipped with terra (see README: writing a mod)."""
