"""Predictability horizon of a chaotic patrol: the predicting intruder's success against its dwell.

The ``predicting`` intruder of :mod:`swarmsearch.sim.intruders` knows, at a random step ``t0``, every
robot's position and controller state to ±``precision`` per component; it forecasts ``dwell`` seconds
on a perturbed copy of the simulator and strikes at the point its forecast leaves unvisited longest;
it succeeds when no robot comes within the visit radius of that point during ``[t0, t0 + dwell]`` of
the true run. Here, on the patrol yard (``scenarios/patrol-yard.toml``: 6 points, radius 1 m, 2
robots), for each planner and precision, every attempt makes one perturbed copy (the same rule as
``evaluate_intruders``: :func:`~swarmsearch.sim.intruders.perturb`) and forecasts the longest dwell;
each shorter dwell reads the same forecast's prefix (common random numbers across dwells). From the
same copies:

* ``success``: 1 − detection probability of the predicting intruder, per dwell;
* ``oracle``: the same with the true run as its forecast (what perfect knowledge buys: it falls at
  long dwells too, when no point stays unvisited that long), and ``blind``: a uniformly random point;
* ``skill`` = (success − blind) / (oracle − blind): the part of perfect knowledge's advantage kept;
* the *measured* horizon: per attempt, the first time the forecast positions of some robot differ
  from the true ones by more than the visit radius (median over attempts; censored attempts count as
  beyond the longest dwell);
* the *Lyapunov* horizon ``ln(a / precision) / λ``: λ is the Lorenz exponent measured by
  :func:`swarmsearch.lyapunov_spectrum` (oscillator time), times the oscillator time per robot second
  (``heading.time_scale`` of a free-roaming group, ``planner_params.time_scale`` of ``chaotic_tour``);
  ``a`` is the attractor's size in the component that sets the route (its standard deviation on the
  attractor): the heading component of a free-roaming Lorenz robot (z), the symbol component of
  ``chaotic_tour`` (x). An error grows like e^{λt} only until it is as large as the attractor; then the
  forecast state is as good as a random point of the attractor, i.e. the forecast route is unrelated.

Planners: ``lorenz`` (free roaming, the heading read from the Lorenz z state, the default embedding),
``chaotic_tour`` with source ``lorenz`` (the scenario's own), and the deterministic ``cyclic`` tour as the
reference (no horizon: a forecast that starts right stays right).

    python benchmarks/predictability.py                 # ~3 min on one core
    python benchmarks/predictability.py --quick         # ~30 s
    python benchmarks/predictability.py --replot docs/results/predictability.json
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

import swarmsearch as ss
from swarmsearch.bench.jobs import with_planner
from swarmsearch.config.presets import table_dict
from swarmsearch.config.scenario import derive, load_scenario
from swarmsearch.dynamics import oscillators as osc
from swarmsearch.dynamics.integrate import RK4, integrate
from swarmsearch.sim.intruders import _copy, _Record, caught, forget_draws, longest_idle, perturb, wilson

PLANNERS = ("lorenz-phase", "chaotic_tour", "cyclic")
DWELLS = (2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0)
QUICK_DWELLS = (2.0, 5.0, 10.0, 15.0, 20.0, 30.0, 40.0)


# ---------------------------------------------------------------------------------------------- setup
def planner_scenario(name: str, duration: float):
    """The patrol yard driven by ``name`` (``chaotic_tour``: the scenario's own, source lorenz)."""
    sc = load_scenario("patrol-yard", sim__duration=duration)
    if name == "chaotic_tour":
        return derive(sc, robots=[{**table_dict(sc.robots[0]), "planner_params": {"source": "lorenz"}}])
    if name == "lorenz-phase":  # free roaming, heading = atan2(y, x) of the Lorenz state
        sc = with_planner(sc, "lorenz")
        g = table_dict(sc.robots[0])
        heading = {k: v for k, v in g["heading"].items() if k != "index"}
        return derive(sc, robots=[{**g, "heading": {**heading, "mode": "phase"}}])
    return with_planner(sc, name)


def chaos_scale(sc) -> dict | None:
    """``{"system", "component", "time_scale"}`` of the orbit that sets the route of the first group, or
    None for a planner without one (``cyclic``)."""
    g = sc.robots[0]
    if g.oscillator == "chaotic_tour":
        pp = dict(g.planner_params or {})
        return {"system": pp.get("source", "lorenz"), "component": int(pp.get("component", 0)),
                "time_scale": float(pp.get("time_scale", 1.0))}
    if g.oscillator in osc.names():
        system = osc.make(g.oscillator)
        if g.heading.mode == "state":
            comp = [int(g.heading.index if g.heading.index is not None else system.heading_index)]
        else:
            comp = [int(i) for i in (g.heading.indices or system.heading_plane)]
        return {"system": g.oscillator, "component": comp, "time_scale": float(g.heading.time_scale)}
    return None


def attractor_size(system: str, component) -> float:
    """The attractor's size in ``component`` (an index, or a list: the rms over them) as its standard
    deviation there (t = 50..550 after the default start)."""
    sysm = osc.make(system)
    traj = np.asarray(integrate(sysm.deriv, np.asarray(sysm.initial, float), 0.01, 55000, RK4, system_name=system))
    comp = np.atleast_1d(component)
    return float(np.sqrt(np.mean(np.var(traj[5000:][:, comp], axis=0))))


def lyapunov(system: str) -> float:
    """The largest Lyapunov exponent (oscillator time), measured."""
    return float(ss.lyapunov_spectrum(osc.make(system), n_exponents=1, t_total=500.0)[0])


# ---------------------------------------------------------------------------------------------- core
def forecast_run(sc, seed: int, precisions, attempts: int, dwells, rng_seed: int = 0) -> dict:
    """One true run of ``sc`` (seed ``seed``, one env) and ``attempts`` forecasts per precision.

    Returns ``{"t0": (A,), "oracle"/"blind": (D, A) bool success, "success": {prec: (D, A) bool},
    "horizon": {prec: (A,) s (inf: within the radius over the whole longest dwell)}}``.
    """
    sim = ss.Simulator(sc, n_envs=1, seed=seed)
    dt, steps = sim.dt, sc.sim.steps
    radius = float(np.max(sim.patrol.table.radius))
    m = np.array([int(math.floor(d / dt + 1e-9)) for d in dwells])
    m_max = int(m.max())
    rng = np.random.default_rng([rng_seed, seed, 6])
    lo = int(math.ceil(sim.patrol.table.warmup / dt - 1e-9))
    if steps - m_max < lo:
        raise SystemExit(f"duration {sc.sim.duration} s too short for warmup + dwell {max(dwells)} s")
    ks = np.sort(rng.integers(lo, steps - m_max + 1, size=attempts))
    true_pos = np.empty((steps + 1,) + sim.positions.shape[1:])
    true_pos[0] = sim.positions[0]
    fc_pos = {p: np.empty((attempts, m_max + 1) + sim.positions.shape[1:]) for p in precisions}
    fc_pick = {p: np.zeros((len(dwells), attempts), np.int64) for p in precisions}
    P = sim.patrol.table.n_points
    for a, k in enumerate(ks):
        while sim.steps_done < k:
            sim.step(1)
            true_pos[sim.steps_done] = sim.positions[0]
        for p in precisions:
            snap = _copy(sim)
            perturb(snap, 0, rng, float(p))
            forget_draws(snap, rng)
            fc_pos[p][a, 0] = snap.positions[0]
            for j in range(1, m_max + 1):
                snap.step(1)
                fc_pos[p][a, j] = snap.positions[0]
            rec = _Record(snap.patrol, 0, dt)
            for i, mi in enumerate(m):
                fc_pick[p][i, a] = _pick(rng, longest_idle(rec, int(k), int(k + mi)))
    while sim.steps_done < steps:
        sim.step(1)
        true_pos[sim.steps_done] = sim.positions[0]
    rec = _Record(sim.patrol, 0, dt)
    out = {"t0": ks * dt, "success": {}, "horizon": {}}
    oracle = np.zeros((len(dwells), attempts), bool)
    blind = np.zeros((len(dwells), attempts), bool)
    for i, mi in enumerate(m):
        hi = ks + mi
        o_pick = np.array([_pick(rng, longest_idle(rec, int(k), int(k + mi))) for k in ks])
        oracle[i] = ~caught(rec, o_pick, ks, hi)
        blind[i] = ~caught(rec, rng.integers(0, P, size=attempts), ks, hi)
    out["oracle"], out["blind"] = oracle, blind
    window = np.arange(m_max + 1)
    for p in precisions:
        s = np.zeros((len(dwells), attempts), bool)
        for i, mi in enumerate(m):
            s[i] = ~caught(rec, fc_pick[p][i], ks, ks + mi)
        out["success"][p] = s
        truth = true_pos[ks[:, None] + window[None, :]]                          # (A, m+1, N, 2)
        err = np.linalg.norm(fc_pos[p] - truth, axis=-1).max(axis=-1)            # (A, m+1)
        over = err > radius
        first = np.where(over.any(axis=1), over.argmax(axis=1), -1)
        out["horizon"][p] = np.where(first >= 0, first * dt, np.inf)
    out["radius"] = radius
    return out


def _pick(rng, score: np.ndarray) -> int:
    top = np.flatnonzero(score == score.max())
    return int(top[0] if len(top) == 1 else top[rng.integers(len(top))])


def half_point(dwells, values, level: float) -> float | None:
    """The dwell where ``values`` (in dwell order) first falls to ``level``, linearly interpolated; None
    when it stays above."""
    d, v = np.asarray(dwells, float), np.asarray(values, float)
    for i in range(1, len(d)):
        if v[i] <= level:
            if v[i - 1] == v[i]:
                return float(d[i])
            return float(d[i - 1] + (v[i - 1] - level) * (d[i] - d[i - 1]) / (v[i - 1] - v[i]))
    return None


def study(planners, precisions, dwells, seeds, attempts, duration) -> dict:
    lam = {}
    rows = []
    for name in planners:
        sc = planner_scenario(name, duration)
        chaos = chaos_scale(sc)
        if chaos is not None:
            sysname = chaos["system"]
            if sysname not in lam:
                lam[sysname] = lyapunov(sysname)
            chaos = {**chaos, "lambda_osc": lam[sysname], "lambda": lam[sysname] * chaos["time_scale"],
                     "a": attractor_size(sysname, chaos["component"])}
        runs = [forecast_run(sc, s, precisions, attempts, dwells) for s in seeds]
        oracle = np.concatenate([r["oracle"] for r in runs], axis=1)
        blind = np.concatenate([r["blind"] for r in runs], axis=1)
        for p in precisions:
            succ = np.concatenate([r["success"][p] for r in runs], axis=1)
            hor = np.concatenate([r["horizon"][p] for r in runs])
            n = succ.shape[1]
            s_mean, o_mean, b_mean = succ.mean(1), oracle.mean(1), blind.mean(1)
            gap = o_mean - b_mean
            skill = np.where(gap >= 0.2, (s_mean - b_mean) / np.where(gap >= 0.2, gap, 1.0), np.nan)  # noise below
            measured = float(np.median(hor))  # inf when over half the attempts stay within the radius
            with np.errstate(invalid="ignore"):  # inf - inf between censored attempts
                quart = np.quantile(hor, [0.25, 0.75])
            lyap = None if chaos is None else math.log(chaos["a"] / p) / chaos["lambda"]
            half = half_point(dwells, s_mean, s_mean[0] / 2)
            ok = ~np.isnan(skill)
            half_skill = half_point(np.asarray(dwells)[ok], skill[ok], 0.5) if ok.sum() > 1 else None
            rows.append({
                "planner": name, "precision": p, "attempts": int(n), "dwells": list(dwells),
                "success": s_mean.tolist(), "ci95": [list(wilson(int(k), n)) for k in succ.sum(1)],
                "oracle": o_mean.tolist(), "blind": b_mean.tolist(),
                "skill": [None if np.isnan(x) else float(x) for x in skill],
                "measured_horizon": measured if np.isfinite(measured) else None,
                "measured_horizon_censored": int(np.isinf(hor).sum()),
                "measured_horizon_quartiles": [float(x) if np.isfinite(x) else None for x in quart],
                "lyapunov_horizon": lyap, "chaos": chaos,
                "half_success_dwell": half, "half_skill_dwell": half_skill,
                "half_over_lyapunov": None if (half is None or lyap is None) else half / lyap,
                "half_skill_over_lyapunov": None if (half_skill is None or lyap is None) else half_skill / lyap,
                "measured_over_lyapunov": None if (lyap is None or not np.isfinite(measured)) else measured / lyap,
            })
    return {"scenario": "patrol-yard", "seeds": list(seeds), "duration": duration, "radius": runs[0]["radius"],
            "rows": rows}


# ---------------------------------------------------------------------------------------------- output
def _f(x, fmt="{:.1f}") -> str:
    return "–" if x is None else fmt.format(x)


def table(result: dict) -> str:
    rows = result["rows"]
    dwells = rows[0]["dwells"]
    lines = ["success (1 - detection) of the predicting intruder by dwell [s]; oracle / blind: perfect forecast /"
             " random point", ""]
    head = f"{'planner':<13}{'prec':>7} {'':<8}" + "".join(f"{d:>6g}" for d in dwells)
    lines.append(head)
    seen = set()
    for r in rows:
        lines.append(f"{r['planner']:<13}{r['precision']:>7.0e} {'success':<8}" + "".join(f"{x:6.2f}" for x in r["success"]))
        if r["planner"] not in seen:
            seen.add(r["planner"])
            for key in ("oracle", "blind"):
                lines.append(f"{'':<13}{'':>7} {key:<8}" + "".join(f"{x:6.2f}" for x in r[key]))
    lines += ["", f"{'planner':<13}{'prec':>7}{'n':>5}{'lambda/s':>9}{'a':>6}{'T_lyap':>8}{'T_meas':>8}{'cens':>6}"
              f"{'d_half':>8}{'d/T_ly':>8}{'d_skill':>8}{'ds/T_ly':>8}{'Tm/T_ly':>8}"]
    for r in rows:
        c = r["chaos"] or {}
        lines.append(f"{r['planner']:<13}{r['precision']:>7.0e}{r['attempts']:>5}{_f(c.get('lambda'), '{:.3f}'):>9}"
                     f"{_f(c.get('a')):>6}{_f(r['lyapunov_horizon']):>8}{_f(r['measured_horizon']):>8}"
                     f"{r['measured_horizon_censored']:>6}{_f(r['half_success_dwell']):>8}"
                     f"{_f(r['half_over_lyapunov'], '{:.2f}'):>8}{_f(r['half_skill_dwell']):>8}"
                     f"{_f(r['half_skill_over_lyapunov'], '{:.2f}'):>8}{_f(r['measured_over_lyapunov'], '{:.2f}'):>8}")
    lines.append("T_lyap = ln(a/precision)/lambda; T_meas = median time to a forecast position error > "
                 f"{result['radius']:g} m ('cens': attempts never over it); d_half: dwell where success = half its "
                 "shortest-dwell value; d_skill: where (success-blind)/(oracle-blind) = 1/2; '–': none in range")
    return "\n".join(lines)


COLORS = {"lorenz": "tab:green", "lorenz-phase": "tab:blue", "chaotic_tour": "tab:red", "cyclic": "0.35"}


def plot(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = result["rows"]
    precs = sorted({r["precision"] for r in rows}, reverse=True)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6), dpi=100, sharey=True)
    for ax, p in zip(axes, precs + precs[:0]):
        for i, r in enumerate(r for r in rows if r["precision"] == p):
            c = COLORS.get(r["planner"], None)
            y_text = 1.15 - 0.05 * i  # one row of horizon labels per planner
            d = np.asarray(r["dwells"])
            ci = np.asarray(r["ci95"])
            ax.fill_between(d, ci[:, 0], ci[:, 1], color=c, alpha=0.12, lw=0)
            ax.plot(d, r["success"], "o-", color=c, lw=2, ms=4, label=f"{r['planner']}: predicting")
            ax.plot(d, r["oracle"], ":", color=c, lw=1.3, label=f"{r['planner']}: perfect forecast" + (" (= predicting)" if r["chaos"] is None else ""))
            if r["lyapunov_horizon"] is not None:
                ax.axvline(r["lyapunov_horizon"], color=c, ls="--", lw=1.3)
                ax.text(r["lyapunov_horizon"] - 0.4, y_text, f"Lyap. {r['lyapunov_horizon']:.0f} s", color=c,
                        ha="right", va="center", fontsize=8)
            if r["measured_horizon"] is not None:
                ax.axvline(r["measured_horizon"], color=c, ls="-.", lw=1.3)
                ax.text(r["measured_horizon"] + 0.4, y_text, f"meas. {r['measured_horizon']:.0f} s", color=c,
                        ha="left", va="center", fontsize=8)
        ax.set_title(f"state known to ±δ, δ = {p:g}", fontsize=11)
        ax.set_xlabel("dwell [s]")
        ax.set_ylim(-0.03, 1.19)
        ax.set_xlim(0, max(rows[0]["dwells"]) + 1)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("intruder success (1 − detection)")
    handles, labels = axes[0].get_legend_handles_labels()
    from matplotlib.lines import Line2D

    handles += [Line2D([], [], color="k", ls="--"), Line2D([], [], color="k", ls="-.")]
    labels += ["Lyapunov horizon ln(a/δ)/λ", "measured horizon (median error > radius)"]
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8.5, frameon=False)
    fig.suptitle("Patrol yard, 2 robots: how long a forecast of a chaotic patrol stays useful", fontsize=12)
    fig.tight_layout(rect=(0, 0.13, 1, 0.97))
    if len(precs) == 1:
        axes[1].axis("off")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a ~30 s version (fewer dwells, attempts, one seed)")
    ap.add_argument("--planners", default=",".join(PLANNERS))
    ap.add_argument("--precisions", default="1e-3,1e-6")
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--attempts", type=int, default=30, help="attempts per seed (each forecasts the longest dwell)")
    ap.add_argument("--duration", type=float, default=700.0, help="length of each true run [s]")
    ap.add_argument("--out", type=Path, default=Path("docs/figures/predictability.png"))
    ap.add_argument("--json", type=Path, default=Path("docs/results/predictability.json"))
    ap.add_argument("--replot", type=Path, default=None, help="redraw the figure and the table from a JSON")
    args = ap.parse_args()
    if args.replot:
        result = json.loads(args.replot.read_text())
    else:
        dwells, seeds, attempts = DWELLS, [int(s) for s in args.seeds.split(",")], args.attempts
        if args.quick:
            dwells, seeds, attempts = QUICK_DWELLS, seeds[:1], min(attempts, 12)
        t = time.perf_counter()
        result = study(args.planners.split(","), [float(p) for p in args.precisions.split(",")], dwells, seeds,
                       attempts, args.duration if not args.quick else min(args.duration, 400.0))
        result["wall_s"] = time.perf_counter() - t
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=1) + "\n")
    print(table(result))
    if "wall_s" in result:
        print(f"wall {result['wall_s']:.0f} s")
    plot(result, args.out)


if __name__ == "__main__":
    main()
