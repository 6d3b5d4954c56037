"""Layer 2 — dynamics: oscillators, Runge–Kutta tableaux, Lyapunov spectra and the chaos report."""
