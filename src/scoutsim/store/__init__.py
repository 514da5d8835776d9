"""Persistence: the SQLite workspace and atomic file writes."""
