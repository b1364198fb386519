"""Commonsense prior tables from language models (section 3.2)."""
