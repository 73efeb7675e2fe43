"""Oracles of the extensions: what the judges compare a student against (never staged into the kernel)."""
