"""Reproduce the paper's figures from the packaged scenarios.

Every picture of the gallery page is written by this script::

    python docs/gallery/make.py                      # all figures, full horizon, into docs/gallery/
    python docs/gallery/make.py --only fig6-lorenz-walls
    python docs/gallery/make.py --quick --out /tmp/gallery   # a short horizon, for a smoke test

Each figure is one packaged scenario run with :func:`swarmsearch.load_scenario`,
:class:`swarmsearch.Simulator` and :func:`swarmsearch.environment.render.plot_run`, the same path as
``swarmsearch run SCENARIO --plot PNG`` (seed 0, at most ~4000 recorded samples). Where a claim needs a
comparison (:data:`COMPARE`: the literal model beside the bridged one, the field off beside the field on,
a fixed obstacle beside the hidden one), the picture has two panels, the same seed in both, each with
the numbers of its run summary (:mod:`swarmsearch.sim.summary`) under it; the moments a summary
records (a hidden obstacle sensed, a target's field entered, a target found) are marked on the path.
``numbers.json`` next to the pictures keeps every panel's summary.
"""

from __future__ import annotations

import argparse
import io
import json
import pathlib
import sys
from collections.abc import Sequence

__all__ = ["COMPARE", "FIGURES", "QUICK_SCALE", "make_figure", "make_gallery", "main", "run_panel"]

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

_LITERAL = {"robots__0__heading__time_scale": 1.0}
_FIELD_OFF = {"targets__0__field": "none"}
_FIXED = {"vdp_obstacles__0__hidden": False}

#: Scenario -> (label of the packaged run, label of the other panel, overrides of the other panel):
#: the literal model (heading.time_scale = 1) beside a bridged scenario, the target's field off beside
#: it on, the VDP obstacle fixed (on the map) beside it hidden. Same seed in both panels.
COMPARE: dict[str, tuple[str, str, dict]] = {
    "fig2-lorenz": ("bridged: time_scale 0.05", "literal: time_scale 1",
                    {**_LITERAL, "arena__extent": [[-1.5, -3.0], [3.0, 2.5]]}),
    "fig6-lorenz-walls": ("bridged: time_scale 0.05", "literal: time_scale 1", _LITERAL),
    "fig7-hamilton-walls": ("bridged: time_scale 0.3", "literal: time_scale 1", _LITERAL),
    "fig10a-lorenz-target-obstacle": ("target field on", "target field off", _FIELD_OFF),
    "fig10b-lorenz-hidden": ("VDP obstacle hidden", "VDP obstacle fixed", _FIXED),
    "fig10c-lorenz-target": ("bridged: time_scale 0.05", "literal: time_scale 1", _LITERAL),
    "fig11a-hamilton-target-obstacle": ("target field on", "target field off", _FIELD_OFF),
    "fig11b-hamilton-hidden": ("VDP obstacle hidden", "VDP obstacle fixed", _FIXED),
    "fig11c-hamilton-target": ("bridged: time_scale 0.3", "literal: time_scale 1", _LITERAL),
    "fig12a-hyperchaos-target-obstacle": ("target field on", "target field off", _FIELD_OFF),
    "fig12b-hyperchaos-hidden": ("VDP obstacle hidden", "VDP obstacle fixed", _FIXED),
    "fig12c-hyperchaos-target": ("target field on", "target field off", _FIELD_OFF),
}

#: Duration scale of ``--quick``: 300 s scenarios run for 1.5 s (150 steps of 0.01 s).
QUICK_SCALE = 0.005

HERE = pathlib.Path(__file__).resolve().parent


def run_panel(scenario: str, overrides: dict | None = None, *, duration_scale: float = 1.0, seed: int = 0):
    """Run one packaged scenario (with ``overrides``) for its duration times ``duration_scale``.

    Returns:
        ``(sim, traj, summary)``: the simulator after the run, its trajectory (at most ~4000 samples)
        and :func:`swarmsearch.sim.summary.env_summary` of env 0.
    """
    import swarmsearch as ss
    from swarmsearch.sim.summary import env_summary

    if not duration_scale > 0:
        raise ss.SwarmsearchError(f"duration scale must be > 0, got {duration_scale!r}")
    ov = dict(overrides or {})
    base = ss.load_scenario(scenario, **ov)
    if duration_scale != 1.0:
        ov["sim__duration"] = base.sim.duration * duration_scale
    sc = ss.load_scenario(scenario, **ov) if ov else base
    sim = ss.Simulator(sc, n_envs=1, seed=seed)
    steps = max(1, sc.sim.steps)
    traj = sim.run(steps, record_every=max(1, steps // 4000))
    return sim, traj, env_summary(sim, 0)


def _fmt(t) -> str:
    return "-" if t is None else f"{t:.1f} s"


def caption(summary: dict) -> str:
    """The numbers of a panel: bounces per wall, then per target and obstacle what happened when."""
    walls = summary["bounces"]["by_wall"]
    lines = []
    if walls and sum(walls.values()) or len(walls) > 1:
        lines.append(f"bounces {summary['bounces']['total']}: " + ", ".join(f"{k} {v}" for k, v in walls.items()))
    for o in summary["vdp_obstacles"]:
        lines.append(f"VDP obstacle {o['index']}{' (hidden)' if o['hidden'] else ''}: sensed {_fmt(o['sensed'])}, "
                     f"field entered {_fmt(o['absorbed'])}")
    for t in summary["targets"]:
        lines.append(f"target {t['index']}{' (hidden)' if t['hidden'] else ''}: field entered {_fmt(t['absorbed'])}, "
                     f"found {_fmt(t['found'])}")
    for s in summary["searches"]:
        lines.append(f"search around target {s['target']}: {_fmt(s['start'])} to {_fmt(s['end'])}")
    return "\n".join(lines)


def _mark(ax, traj, t, style: dict, label: str) -> None:
    """Mark where robot 0 was at time ``t`` (the nearest recorded sample)."""
    import numpy as np

    if t is None:
        return
    i = int(np.argmin(np.abs(traj.t - t)))
    x, y = traj.positions[i, 0, 0]
    ax.plot([x], [y], linestyle="none", zorder=8, label=label, **style)


def window(summary: dict) -> tuple[float, float] | None:
    """The stretch of time a figure's claim is about, drawn bold in both panels: from 3 s before the
    robot entered the first target's field to 3 s after it found it, or 5 s either side of the moment a
    hidden obstacle was sensed; ``None`` for neither."""
    for o in summary["vdp_obstacles"]:
        if o["hidden"] and o["sensed"] is not None:
            return o["sensed"] - 5.0, o["sensed"] + 5.0
    for t in summary["targets"]:
        if not t["hidden"] and t["absorbed"] is not None and t["found"] is not None:
            return t["absorbed"] - 3.0, t["found"] + 3.0
    return None


def _panel_png(sim, traj, summary, title: str, dpi: int, bold: tuple[float, float] | None = None) -> bytes:
    import matplotlib.pyplot as plt

    from swarmsearch.environment.render import plot_run

    fig = plot_run(sim, traj, None, title=title)
    ax = fig.axes[0]
    if bold is not None:
        sel = (traj.t >= bold[0]) & (traj.t <= bold[1])
        ax.plot(traj.positions[sel, 0, 0, 0], traj.positions[sel, 0, 0, 1], color="black", lw=2.2, zorder=7,
                label=f"path {max(bold[0], 0.0):.0f}-{bold[1]:.0f} s")
    for o in summary["vdp_obstacles"]:
        if o["hidden"]:
            _mark(ax, traj, o["sensed"], dict(marker="X", ms=10, mfc="yellow", mec="black"),
                  f"obstacle {o['index']} sensed {_fmt(o['sensed'])}")
        else:
            _mark(ax, traj, o["absorbed"], dict(marker="P", ms=9, mfc="deepskyblue", mec="black"),
                  f"obstacle {o['index']} field entered {_fmt(o['absorbed'])}")
    for t in summary["targets"]:
        _mark(ax, traj, t["absorbed"], dict(marker="D", ms=7, mfc="orange", mec="black"),
              f"target {t['index']} field entered {_fmt(t['absorbed'])}")
        _mark(ax, traj, t["found"], dict(marker="*", ms=14, mfc="red", mec="black"),
              f"target {t['index']} found {_fmt(t['found'])}")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize=7, framealpha=0.7)
    text = caption(summary)
    if text:
        fig.text(0.02, 0.005, text, fontsize=7, family="monospace", va="bottom")
        fig.subplots_adjust(bottom=0.12 + 0.028 * text.count("\n"))
    buf = io.BytesIO()
    fig.savefig(buf, dpi=dpi, format="png")
    plt.close(fig)
    return buf.getvalue()


def make_figure(scenario: str, out: pathlib.Path, *, duration_scale: float = 1.0, seed: int = 0,
                dpi: int = 90, numbers: dict | None = None) -> pathlib.Path:
    """Run one packaged scenario (and its comparison, where :data:`COMPARE` has one) and write its picture.

    Args:
        scenario: a packaged scenario name (``swarmsearch list``).
        out: output directory; the picture is ``out / f"{scenario}.png"``.
        duration_scale: multiplies the scenario's ``sim.duration`` (> 0).
        seed: simulator seed (the CLI's default is 0).
        dpi: resolution of the PNG (each panel is 6.4 in square).
        numbers: a dict to record the panels' summaries in (``numbers[scenario][label]``).

    Returns:
        The path of the PNG written.
    """
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt

    panels = []
    mine, other, overrides = COMPARE.get(scenario, (None, None, None))
    runs = [(mine, None)] + ([(other, overrides)] if overrides is not None else [])
    bold = None
    for i, (label, ov) in enumerate(runs):
        sim, traj, summary = run_panel(scenario, ov, duration_scale=duration_scale, seed=seed)
        if i == 0 and len(runs) > 1 and overrides is not _LITERAL:
            bold = window(summary)  # the same stretch of time, bold in both panels
        title = f"{scenario}{' — ' + label if label else ''}\nt = {sim.time:.0f} s, coverage {sim.coverage[0]:.1%}"
        panels.append(_panel_png(sim, traj, summary, title, dpi, bold))
        if numbers is not None:
            numbers.setdefault(scenario, {})[label or "packaged"] = summary
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{scenario}.png"
    if len(panels) == 1:
        path.write_bytes(panels[0])
        _shrink(path)
        return path
    images = [mpimg.imread(io.BytesIO(p), format="png") for p in panels]
    h = max(im.shape[0] for im in images)
    w = sum(im.shape[1] for im in images)
    fig = plt.figure(figsize=(w / dpi, h / dpi), dpi=dpi)
    x = 0.0
    for im in images:
        ax = fig.add_axes((x / w, 1 - im.shape[0] / h, im.shape[1] / w, im.shape[0] / h))
        ax.imshow(im)
        ax.axis("off")
        x += im.shape[1]
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    _shrink(path)
    return path


def _shrink(path: pathlib.Path, colours: int = 96) -> None:
    """Rewrite a PNG with an adaptive palette of ``colours`` colours (the pictures are flat colours and
    thin lines; a full-colour PNG of a 300 s path is several times larger for no visible gain)."""
    from PIL import Image

    with Image.open(path) as im:
        small = im.convert("RGB").quantize(colors=colours, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    small.save(path, optimize=True)


def make_gallery(out: pathlib.Path, *, only: Sequence[str] = (), duration_scale: float = 1.0, seed: int = 0,
                 dpi: int = 90, verbose: bool = False) -> list[pathlib.Path]:
    """Write the pictures of the gallery (all of :data:`FIGURES`, or those named in ``only``) and
    ``numbers.json`` (every panel's run summary; entries of figures not made this time are kept).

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
    store = out / "numbers.json"
    numbers = json.loads(store.read_text()) if store.exists() else {}
    paths = []
    for label, scenario in FIGURES.items():
        if wanted and scenario not in wanted:
            continue
        numbers.pop(scenario, None)
        path = make_figure(scenario, out, duration_scale=duration_scale, seed=seed, dpi=dpi, numbers=numbers)
        if verbose:
            print(f"fig. {label:>3}: {path}")
        paths.append(path)
    order = {s: i for i, s in enumerate(FIGURES.values())}
    numbers = dict(sorted(numbers.items(), key=lambda kv: order.get(kv[0], len(order))))
    store.write_text(json.dumps({"seed": seed, "duration_scale": duration_scale,
                                 **{k: v for k, v in numbers.items() if k in order}}, indent=1) + "\n")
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
