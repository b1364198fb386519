"""Commonsense prior tables (object and room) for a goal from a language model."""
