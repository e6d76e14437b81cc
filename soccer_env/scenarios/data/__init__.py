"""Named scenarios as TOML files (a package so the files ship with the wheel)."""
