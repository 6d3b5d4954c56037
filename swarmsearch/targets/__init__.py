"""Layer 4 — targets: Van der Pol fields, detection, concentric search, discovery records."""
