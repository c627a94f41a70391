# The defaults (docs/design.md, "Two configurations"): what a run uses without --config.
# Named so that every command takes it (`--config default`, `preset: default`); it writes
# nothing out, so it is always the current defaults.
version: 4
