"""What coupling across robots does to a team's search (docs/coupling.md).

A team of hyperchaos robots (one n-double-scroll cell per robot, alpha = 9, beta = 12.787, the
``chua-search`` heading: state mode on x, gain 0.307, time scale 0.1758, no coverage bias) in the
20 m open square (dt 0.05 s), coupled along the paper's chain (``graph = "path"``): uncoupled,
x- and y-diffusive (the paper's D) and y-repulsive (``law = "repulsive"``, width 0.1) at several
strengths, on 4, 8, 16 and 32 robots. Each cell of the grid runs ``--envs`` envs for 2.5 Koopman
T90s and reports the measures of :mod:`swarmsearch.bench.coupling`; λ1 of the coupled 4-cell
network (oscillator time) is measured by Benettin/QR for every law and strength.

    python benchmarks/coupling_study.py --out docs/figures/coupling.png --json docs/figures/coupling.json
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import swarmsearch as ss
from swarmsearch.bench.coupling import CONDITIONS, coupled_team, measure_coupling
from swarmsearch.dynamics import oscillators as osc
from swarmsearch.dynamics.lyapunov import lyapunov_spectrum

MEASURES = (("sync_error", "sync error |x_i - x_j|", "log"), ("heading_alignment", "heading alignment <cos>", "linear"),
            ("t90_ratio", "T90 / Koopman T90", "linear"), ("redundancy90", "redundancy at 90 %", "linear"),
            ("entropy_rate", "entropy rate [bits]", "linear"), ("lambda1", "λ1 of 4 coupled cells [1/s]", "linear"))


def lambda1(law: str, component: str, strength: float, width: float, cells: int = 4) -> float:
    system = osc.make("hyperchaos", cells=cells, coupling=component, strength=strength, graph="path", law=law,
                      width=width)
    x0 = np.array([0.1, -0.1, 0.1] * cells) + 0.05 * np.sin(np.arange(3 * cells))
    return float(lyapunov_spectrum(system, x0, dt=0.01, t_transient=50.0, t_total=300.0, n_exponents=1)[0])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="4,8,16,32")
    ap.add_argument("--strengths", default="0.01,0.1,0.3,0.9")
    ap.add_argument("--envs", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--width", type=float, default=0.1)
    ap.add_argument("--horizon", type=float, default=2.5, help="run length in Koopman T90s")
    ap.add_argument("--out", type=Path, default=Path("coupling.png"))
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--replot", type=Path, default=None, help="redraw the figure from a JSON written before")
    args = ap.parse_args()
    sizes = [int(n) for n in args.robots.split(",")]
    if args.replot:
        rows = json.loads(args.replot.read_text())["rows"]
        plot(rows, sizes, args.out)
        print(table(rows))
        return
    strengths = [float(d) for d in args.strengths.split(",")]
    base = ss.load_scenario("open-square", sim__dt=0.05)
    rows = []
    t0 = time.perf_counter()
    for label, law, comp in CONDITIONS:
        for d in ([0.0] if label == "uncoupled" else strengths):
            lam = lambda1(law, comp, d, args.width)
            for n in sizes:
                sc = coupled_team(base, n, law=law, component=comp, strength=d, width=args.width)
                koop = 1842.07 / n  # A ln 10 / (N 2 r v), 400 m^2, r = 0.25 m, v = 1 m/s
                r = measure_coupling(sc, n_envs=args.envs, seed=args.seed, duration=args.horizon * koop)
                row = {"condition": label, "law": law, "component": comp, "strength": d, "robots": n,
                       "lambda1": lam, **r}
                rows.append(row)
                print(f"{label:>12} D={d:<5g} N={n:<3d} sync {r['sync_error']:.3g} align {r['heading_alignment']:.3f} "
                      f"T90/K {r['t90_ratio']:.3f} red90 {r['redundancy90']:.2f} H {r['entropy_rate']:.3f} "
                      f"escaped {r['escaped']:.2f} lambda1 {lam:.3f} ({time.perf_counter() - t0:.0f} s)", flush=True)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"command": "python benchmarks/coupling_study.py " + " ".join(
            f"--{k} {v}" for k, v in vars(args).items() if v is not None and k not in ("out", "json", "replot")),
            "rows": rows}, indent=1))
    plot(rows, sizes, args.out)
    print(table(rows))
    print(f"wrote {args.out} ({time.perf_counter() - t0:.0f} s)")


def _f(v: float, digits: int = 3) -> str:
    return "—" if v is None or not np.isfinite(v) else f"{v:.{digits}g}"


def table(rows: list[dict]) -> str:
    """The markdown table of docs/coupling.md: every condition and team size."""
    lines = ["| coupling | D | N | sync error | heading alignment | T90 / Koopman (quartiles) | redundancy at 90 % "
             "| entropy rate [bits] | envs escaped | λ1 (4 cells) |", "|---" * 10 + "|"]
    for r in rows:
        q = r.get("t90_ratio_iqr", [float("nan")] * 2)
        lines.append(f"| {r['condition']} | {r['strength']:g} | {r['robots']} | {_f(r['sync_error'])} | "
                     f"{_f(r['heading_alignment'], 2)} | {_f(r['t90_ratio'])} ({_f(q[0])}–{_f(q[1])}) | "
                     f"{_f(r['redundancy90'])} | {_f(r['entropy_rate'])} | {r['escaped']:.2f} | {_f(r['lambda1'])} |")
    return "\n".join(lines)


def plot(rows: list[dict], sizes: list[int], out: Path) -> None:
    """Six panels against the coupling strength: one colour per law, one marker per team size; the
    dotted lines are the uncoupled teams; a cross marks a cell whose envs left the attractor."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5))
    colors = {"x-diffusive": "tab:orange", "y-diffusive": "tab:blue", "y-repulsive": "tab:red"}
    marks = dict(zip(sizes, "osD^v<>"))
    for ax, (key, title, scale) in zip(axes.ravel(), MEASURES):
        for n in (sizes if key != "lambda1" else sizes[:1]):
            base = [r[key] for r in rows if r["condition"] == "uncoupled" and r["robots"] == n]
            if base:
                ax.axhline(base[0], color="0.5", ls=":", lw=1)
            for cond, color in colors.items():
                pts = sorted((r["strength"], r[key], r["escaped"]) for r in rows
                             if r["condition"] == cond and r["robots"] == n)
                if not pts:
                    continue
                d, v, esc = (np.array(a, dtype=float) for a in zip(*pts))
                ax.plot(d, v, marker=marks[n], color=color, alpha=0.85, ms=5, lw=1)
                if key != "lambda1" and (esc > 0).any():  # (a cell where every env escaped has no sync values)
                    ax.plot(d[esc > 0], v[esc > 0], "x", color="k", ms=7)
        ax.set_xscale("log")
        ax.set_yscale(scale)
        ax.set_xlabel("coupling strength D")
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    handles = [Line2D([], [], color=c, lw=2, label=k) for k, c in colors.items()]
    handles += [Line2D([], [], color="0.3", marker=m, ls="", label=f"N = {n}") for n, m in marks.items()]
    handles += [Line2D([], [], color="0.5", ls=":", label="uncoupled"),
                Line2D([], [], color="k", marker="x", ls="", label="cells left the attractor")]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False)
    fig.suptitle("Coupling across robots: hyperchaos teams on the paper's chain (path graph), 20 m open square")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main()
