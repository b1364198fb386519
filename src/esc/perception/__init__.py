"""Open-vocabulary grounding of object and room prompts (paper section 3.1)."""
