"""Open-vocabulary grounding of object and room prompts in RGB frames."""
