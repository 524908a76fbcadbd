"""Measurements of the particle walls against their reference codes (issue 14; docs/fidelity-notes.md)."""
