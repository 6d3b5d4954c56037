"""Draw the package's layers (from the import contract and the code's imports) and one step.

Usage: ``python docs/figures/make_architecture.py docs/figures/layers.png docs/figures/step.png``

The layers are read from ``[tool.importlinter]`` in ``pyproject.toml``; the arrows are the imports
between them, counted by grimp (import-linter's graph builder) in the code as it stands. Every arrow
points down: a layer imports only from the layers below it.
"""

from __future__ import annotations

import pathlib
import sys

try:
    import tomllib
except ImportError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

import grimp
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]


def layers() -> list[list[str]]:
    """The layers of the contract, top first; each a list of sibling packages."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    contract = next(c for c in config["contracts"] if c["type"] == "layers")
    return [[m.strip() for m in layer.split("|")] for layer in contract["layers"]]


def import_counts(graph, packages: list[str]) -> dict[tuple[str, str], int]:
    """``{(importer, imported): number of module-level imports}`` between the packages."""
    counts: dict[tuple[str, str], int] = {}
    for a in packages:
        mods_a = {a} | (graph.find_descendants(a) if not graph.is_module_squashed(a) and _is_package(graph, a) else set())
        for b in packages:
            if a == b:
                continue
            mods_b = {b} | (graph.find_descendants(b) if _is_package(graph, b) else set())
            n = sum(1 for m in mods_a for k in graph.find_modules_directly_imported_by(m) if k in mods_b)
            if n:
                counts[a, b] = n
    return counts


def _is_package(graph, name: str) -> bool:
    try:
        return bool(graph.find_children(name))
    except (ValueError, KeyError):
        return False


DESCRIPTIONS = {
    "cli": "command line", "tune": "knob tuning", "bench": "benchmark harness", "testing": "shipped checks",
    "rl": "SB3 and TorchRL adapters",
    "rerun_log": "Rerun recordings", "replay": "replay page",
    "environment": "TeamCore: PettingZoo, vector env, rewards",
    "sim": "setup · state · step phases · compiled move · threads",
    "config": "loading, checks, presets", "team": "planners, probes, steering, strategies, radio",
    "targets": "VDP fields, detection, search, motion", "world": "arena, mirror, angles, cells, disks, coverage",
    "dynamics": "oscillator families table, fields, Runge–Kutta, heading map, Lyapunov",
    "schema": "scenario data types (pydantic)", "limits": "limits table",
    "errors": "exception types", "compiled": "bound kernels", "files": "checked reader", "flags": "CLI numbers",
}


def draw_layers(path: str) -> None:
    rows = layers()
    graph = grimp.build_graph("swarmsearch", include_external_packages=False)
    packages = [p for row in rows for p in row]
    counts = import_counts(graph, packages)
    fig, ax = plt.subplots(figsize=(9, 10))
    pos: dict[str, tuple[float, float]] = {}
    h, gap = 0.55, 0.35
    for r, row in enumerate(rows):
        y = -r * (h + gap)
        width = 7.6 / len(row)
        for c, name in enumerate(row):
            x = 0.2 + c * width
            short = name.split(".")[-1]
            modules = len(graph.find_descendants(name)) + 1 if _is_package(graph, name) else 1
            ax.add_patch(FancyBboxPatch((x, y), width - 0.2, h, boxstyle="round,pad=0.02", fc="#dce8f5", ec="#34495e"))
            ax.text(x + 0.12, y + h * 0.62, short, fontsize=11, weight="bold", va="center")
            ax.text(x + 0.12, y + h * 0.27, f"{DESCRIPTIONS.get(short, '')}  ({modules} modules)", fontsize=8,
                    va="center", color="#34495e")
            pos[name] = (x + (width - 0.2) / 2, y)
    order = {p: i for i, p in enumerate(packages)}
    mid = (len(packages) - 1) / 2
    for (a, b), n in counts.items():
        (xa, ya), (xb, yb) = pos[a], pos[b]
        xa += (order[b] - mid) * 0.22  # each importer leaves, and each imported is entered, at its own place
        xb += (order[a] - mid) * 0.22
        up = yb > ya
        ax.add_patch(FancyArrowPatch((xa, ya), (xb, yb + h), arrowstyle="-|>", mutation_scale=8,
                                     color="#c0392b" if up else "#5d6d7e", lw=0.5 + 0.12 * min(n, 12), alpha=0.55))
    ax.set_xlim(0, 8)
    ax.set_ylim(-len(rows) * (h + gap), h + 0.3)
    ax.axis("off")
    ax.set_title("swarmsearch layers: every import points down (grey; a red arrow would run back up)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


STEP = [
    ("actions", "speed scale, turn rate (env / RL)"),
    ("heading", "θ = σ·g·raw + φ   (eqs. 7–10)"),
    ("chord", "v·dt·(cos θ, sin θ)   (eq. 1)"),
    ("fields · search disk", "VDP blend (eqs. 13–17), concentric mirror: compiled, before the kernel, where they act"),
    ("mirror mapping", "clear cell? else walls: (σ, φ) → (−σ, 2α − φ)   (eqs. 11–12)"),
    ("coverage", "footprint only when the robot leaves its slack"),
    ("oscillator", "one Runge–Kutta step of time_scale·dt"),
    ("detect · radio", "targets found, components, knowledge spread"),
]


def draw_step(path: str) -> None:
    fig, ax = plt.subplots(figsize=(7.5, 6.2))
    n = len(STEP)
    for k, (name, what) in enumerate(STEP):
        y = (n - 1 - k) * 0.8
        inside = k in (1, 2, 4, 5, 6)
        ax.add_patch(FancyBboxPatch((0.2, y), 6.6, 0.55, boxstyle="round,pad=0.02",
                                    fc="#fdebd0" if inside else ("#eaf2f8" if k == 3 else "#e8f6f3"), ec="#34495e"))
        ax.text(0.35, y + 0.36, name, fontsize=10, weight="bold")
        ax.text(0.35, y + 0.12, what, fontsize=8, color="#34495e")
        if k < n - 1:
            ax.annotate("", (3.5, y - 0.22), (3.5, y + 0.0), arrowprops=dict(arrowstyle="-|>", color="#7f8c8d"))
    ax.text(6.95, 3.3, "one compiled call\n(sim/kernels.py),\nrobot by robot", fontsize=8, color="#a04000",
            rotation=90, va="center")
    ax.set_xlim(0, 7.4)
    ax.set_ylim(-0.3, n * 0.8)
    ax.axis("off")
    ax.set_title("One step of every robot of every env", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    out_layers = sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "docs/figures/layers.png")
    out_step = sys.argv[2] if len(sys.argv) > 2 else str(ROOT / "docs/figures/step.png")
    draw_layers(out_layers)
    draw_step(out_step)
