"""ObjectNav evaluation: per-episode records, summaries and the paper-style report."""
