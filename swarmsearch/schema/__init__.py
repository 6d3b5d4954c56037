"""Layer 1 — the scenario schema: plain data types that every other layer reads."""
