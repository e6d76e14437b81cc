"""Figure modules for scripts/reproduce.py."""
