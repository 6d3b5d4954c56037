"""Layer 6 — configuration files: loading and checking scenarios, presets (needs world and dynamics)."""
