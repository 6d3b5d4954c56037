"""Layer 3 — the world: arena geometry (shapely at setup), mirror mapping, the coverage grid."""
