"""Layer 5 — the team: planners and heading maps, steering strategies, the radio graph and knowledge spread."""
