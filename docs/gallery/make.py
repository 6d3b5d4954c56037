"""Reproduce the paper's figures from the packaged scenarios.

Every picture of the gallery page is written by this script::

    python docs/gallery/make.py                      # all figures, full horizon, into docs/gallery/
    python docs/gallery/make.py --only fig6-lorenz-walls
    python docs/gallery/make.py --quick --out /tmp/gallery   # a short horizon, for a smoke test

Each figure is one packaged scenario run with :func:`swarmsearch.load_scenario`,
:class:`swarmsearch.Simulator` and :func:`swarmsearch.environment.render.plot_run`, the same path as
``swarmsearch run SCENARIO --plot PNG`` (seed 0, at most ~4000 recorded samples).
"""

from __future__ import annotations

import argparse
import pathlib
import sys
from collections.abc import Sequence

__all__ = ["FIGURES", "QUICK_SCALE", "make_figure", "make_gallery", "main"]

#: Paper figure label -> packaged scenario, in the order of the paper.
FIGURES: dict[str, str] = {
    "2": "fig2-lorenz",
    "3": "fig3-hamilton",
    "4": "fig4-hyperchaos",
    "6": "fig6-lorenz-walls",
    "7": "fig7-hamilton-walls",
    "8": "fig8-hyperchaos-walls",
    "10a": "fig10a-lorenz-target-obstacle",
    "10b": "fig10b-lorenz-hidden",
    "10c": "fig10c-lorenz-target",
    "11a": "fig11a-hamilton-target-obstacle",
    "11b": "fig11b-hamilton-hidden",
    "11c": "fig11c-hamilton-target",
    "12a": "fig12a-hyperchaos-target-obstacle",
    "12b": "fig12b-hyperchaos-hidden",
    "12c": "fig12c-hyperchaos-target",
}

#: Duration scale of ``--quick``: 300 s scenarios run for 1.5 s (150 steps of 0.01 s).
QUICK_SCALE = 0.005

HERE = pathlib.Path(__file__).resolve().parent


def make_figure(scenario: str, out: pathlib.Path, *, duration_scale: float = 1.0, seed: int = 0,
                dpi: int = 90) -> pathlib.Path:
    """Run one packaged scenario and write its paper-style picture.

    Args:
        scenario: a packaged scenario name (``swarmsearch list``).
        out: output directory; the picture is ``out / f"{scenario}.png"``.
        duration_scale: multiplies the scenario's ``sim.duration`` (> 0).
        seed: simulator seed (the CLI's default is 0).
        dpi: resolution of the PNG (the figure is 6.4 in square).

    Returns:
        The path of the PNG written.
    """
    import matplotlib.pyplot as plt

    import swarmsearch as ss
    from swarmsearch.environment.render import plot_run

    if not duration_scale > 0:
        raise ss.SwarmsearchError(f"duration scale must be > 0, got {duration_scale!r}")
    base = ss.load_scenario(scenario)
    sc = ss.load_scenario(scenario, sim__duration=base.sim.duration * duration_scale) if duration_scale != 1.0 else base
    sim = ss.Simulator(sc, n_envs=1, seed=seed)
    steps = max(1, sc.sim.steps)
    traj = sim.run(steps, record_every=max(1, steps // 4000))
    fig = plot_run(sim, traj, None)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{scenario}.png"
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def make_gallery(out: pathlib.Path, *, only: Sequence[str] = (), duration_scale: float = 1.0, seed: int = 0,
                 dpi: int = 90, verbose: bool = False) -> list[pathlib.Path]:
    """Write the pictures of the gallery (all of :data:`FIGURES`, or those named in ``only``).

    Args:
        out: output directory.
        only: scenario names or paper labels (``"6"``, ``"10a"``) to restrict to; empty: all.
        duration_scale: multiplies every scenario's duration.
        seed: simulator seed.
        dpi: resolution of the PNGs.
        verbose: print one line per picture.

    Returns:
        The paths written, in the order of :data:`FIGURES`.
    """
    from swarmsearch.errors import SwarmsearchError, did_you_mean

    wanted = set()
    for name in only:
        if name in FIGURES:
            wanted.add(FIGURES[name])
        elif name in FIGURES.values():
            wanted.add(name)
        else:
            choices = list(FIGURES.values())
            raise SwarmsearchError(f"not a gallery figure: {name!r}" + did_you_mean(name, choices))
    paths = []
    for label, scenario in FIGURES.items():
        if wanted and scenario not in wanted:
            continue
        path = make_figure(scenario, out, duration_scale=duration_scale, seed=seed, dpi=dpi)
        if verbose:
            print(f"fig. {label:>3}: {path}")
        paths.append(path)
    return paths


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: ``python docs/gallery/make.py [--quick | --duration-scale F] [--out DIR] [--only ...]``."""
    p = argparse.ArgumentParser(description="Reproduce the paper's figures from the packaged scenarios.")
    p.add_argument("--out", type=pathlib.Path, default=HERE, help="output directory (default: docs/gallery)")
    p.add_argument("--duration-scale", type=float, default=1.0, help="multiply every scenario's duration")
    p.add_argument("--quick", action="store_true", help=f"short horizon (duration scale {QUICK_SCALE})")
    p.add_argument("--only", nargs="+", default=(), metavar="FIG", help="scenario names or paper labels (6, 10a)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--dpi", type=int, default=90)
    args = p.parse_args(argv)
    from swarmsearch.errors import SwarmsearchError

    scale = QUICK_SCALE if args.quick else args.duration_scale
    try:
        make_gallery(args.out, only=args.only, duration_scale=scale, seed=args.seed, dpi=args.dpi, verbose=True)
    except SwarmsearchError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
