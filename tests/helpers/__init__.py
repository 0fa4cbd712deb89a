"""Helpers that several test modules share (clients, waits, analysed windows)."""
