"""`python -m terra`: the same command line as the `terra` script (the engine lives in
`engine/`, `systems/` and `game/`; this package only names the command)."""
