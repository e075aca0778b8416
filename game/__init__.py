"""The terra demo: scene setup, world config and the `terra` command line."""
