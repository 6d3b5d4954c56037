"""The ``swarmsearch`` command line (also ``python -m swarmsearch``).

Every command turns bad input into one line on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import textwrap
import time
from pathlib import Path

import numpy as np

from .errors import SwarmsearchError, error_line, printable, slug
from .files import replacing
from .flags import number_type

__all__ = ["build_parser", "main"]


class UsageError(SwarmsearchError):
    """Bad command-line usage."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2, no usage dump
        raise UsageError(f"{self.prog}: {message}")


_positive_float = number_type(float, positive=True)
_positive_int = number_type(int, positive=True)
_nonneg_int = number_type(int, positive=False)


def _team_sizes(text: str) -> int | list[int]:
    """``N`` (one team) or ``N1,N2,...`` (tuning over team sizes)."""
    if "," not in text:
        return _positive_int(text)
    return [_positive_int(part.strip()) for part in text.split(",") if part.strip()] or _positive_int("")


#: Figure formats of ``run --plot``.
PLOT_SUFFIXES = (".png", ".pdf", ".svg")


def _suffixed(suffixes: tuple[str, ...], flag: str):
    """A path argument that must end in one of ``suffixes`` (checked before anything runs)."""
    def parse(text: str) -> Path:
        path = Path(text)
        if path.suffix.lower() not in suffixes or not path.stem:
            raise argparse.ArgumentTypeError(f"{printable(text)!s}: expected a {' / '.join(suffixes)} file")
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{printable(text)}: is a directory")
        return path
    return parse


def _param(text: str) -> tuple[str, float | str]:
    """``k=v``: a number where ``v`` parses as one, else the string (``coupling=x``, ``graph=ring``)."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip() or not value.strip():
        raise argparse.ArgumentTypeError(f"expected k=v, got {text!r}")
    try:
        return key.strip(), float(value)
    except ValueError:
        return key.strip(), value.strip()


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every sub-command."""
    from . import __version__

    p = _Parser(prog="swarmsearch", description="Cooperative search by chaotic mobile robots.")
    p.add_argument("--version", action="version", version=f"swarmsearch {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    sub.required = True

    sub.add_parser("list", help="packaged scenarios, oscillators and planners")

    v = sub.add_parser("validate", help="check scenario files; exit 2 with one line per problem")
    v.add_argument("files", nargs="+", metavar="FILE")

    r = sub.add_parser("run", help="simulate a scenario and write its trajectory and summary")
    r.add_argument("scenario", metavar="SCENARIO", help="a packaged scenario name or a .toml file")
    r.add_argument("--seed", type=_nonneg_int, default=0)
    r.add_argument("--duration", type=_positive_float, default=None, help="seconds (default: the scenario's)")
    r.add_argument("--envs", type=_positive_int, default=1, help="independent environments stepped together")
    r.add_argument("--out", type=Path, default=None, help="output directory (default runs/<scenario>)")
    r.add_argument("--plot", type=_suffixed(PLOT_SUFFIXES, "--plot"), default=None, metavar="PNG",
                   help="figure file (.png, .pdf, .svg)")
    r.add_argument("--animate", type=_suffixed((".gif",), "--animate"), default=None, metavar="GIF")
    r.add_argument("--html", type=_suffixed((".html", ".htm"), "--html"), default=None, metavar="HTML",
                   help="replay page: one self-contained HTML file (docs/replay.md)")
    r.add_argument("--rerun", type=_suffixed((".rrd",), "--rerun"), default=None, metavar="RRD",
                   help="Rerun recording of the run (env 0), for the Rerun viewer; needs the rerun extra "
                        "(docs/replay.md)")
    r.add_argument("--record-every", type=_positive_int, default=None, metavar="K",
                   help="record every K steps (default: at most ~4000 samples)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")

    c = sub.add_parser("chaos", help="Lyapunov spectrum of an oscillator and a verdict")
    c.add_argument("oscillator", metavar="OSCILLATOR")
    c.add_argument("--param", type=_param, action="append", default=[], metavar="k=v")
    c.add_argument("--cells", type=_positive_int, default=None, help="cells of a coupled network (hyperchaos)")
    c.add_argument("--dt", type=_positive_float, default=0.01)
    c.add_argument("--transient", type=_positive_float, default=100.0, help="seconds discarded")
    c.add_argument("--total", type=_positive_float, default=2000.0, help="seconds averaged")
    c.add_argument("--json", action="store_true", help="print the report as JSON")

    from .bench.cli import add_arguments as _bench_arguments

    _bench_arguments(sub.add_parser("bench", help="benchmark planners on suites or scenarios"))

    w = sub.add_parser("view", help="write the replay page of a run folder and print its path")
    w.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="the --out folder of swarmsearch run")
    w.add_argument("--out", type=_suffixed((".html", ".htm"), "--out"), default=None, metavar="HTML",
                   help="the page (default RUN_DIR.html beside the folder)")

    t = sub.add_parser("tune", help="tune a chaotic planner's knobs for a scenario (chaos enforced)")
    t.add_argument("scenario", metavar="SCENARIO")
    t.add_argument("--planner", required=True, help="an oscillator name")
    t.add_argument("--budget", type=_positive_int, default=16, help="candidates to try")
    t.add_argument("--seeds", type=_positive_int, default=3, help="runs per candidate")
    t.add_argument("--robots", type=_team_sizes, default=None,
                   help="team size (default: the scenario's), or team sizes 4,8,16,32: score by the mean ratio to "
                        "Koopman's T90 over them")
    t.add_argument("--duration", type=_positive_float, default=None, help="seconds per run")
    t.add_argument("--dt", type=_positive_float, default=None, help="step size (validated like the scenario's)")
    t.add_argument("--objective", choices=("t90", "targets"), default="t90")
    t.add_argument("--seed", type=_nonneg_int, default=0, help="seed of the candidate draws")
    t.add_argument("--param", type=_param, action="append", default=[], metavar="k=v",
                   help="oscillator parameter (repeatable)")
    from .bench.defaults import EXECUTORS

    t.add_argument("--executor", choices=EXECUTORS, default="process")
    t.add_argument("--workers", type=_positive_int, default=None)
    t.add_argument("--scheduler", default=None, help="dask scheduler or ray address")
    t.add_argument("--name", default=None, help="preset name (default <planner>-<scenario>)")
    t.add_argument("--from", dest="start", default=None, metavar="PRESET",
                   help="retune a preset: its knobs are the first candidate")
    t.add_argument("--out", type=Path, default=None, help="preset file (default runs/tune/<name>.toml)")
    return p


# ---------------------------------------------------------------------- commands
def cmd_list(args) -> int:
    from .dynamics import oscillators as osc
    from .team.planners import planner_names
    from .config.scenario import list_scenarios, scenario_description

    width = shutil.get_terminal_size().columns
    print("scenarios:")  # names and descriptions come from files: printed through printable, as elsewhere
    for name in list_scenarios():
        try:  # the description only: `validate` checks the scenarios
            desc = scenario_description(name).strip().splitlines()
        except SwarmsearchError as exc:  # a broken file on SWARMSEARCH_SCENARIO_PATH: said, the rest listed
            desc = [f"(invalid: {_one_line(exc)})"]
        print(_wrapped(f"  {name:34s} ", " ".join(" ".join(desc).split()), width))
    print("oscillators:")
    for name in osc.names():
        print(f"  {name}")
    print("planners:")
    print(textwrap.fill(", ".join(planner_names()), width=max(width, 42), initial_indent="  ", subsequent_indent="  "))
    from .config.presets import list_presets, load_preset

    print("presets (tuned planners, usable as --planners):")
    for name in list_presets():
        preset = load_preset(name)
        sizes = f" [tuned for {preset.team_range}]" if preset.team_sizes else ""
        print(_wrapped(f"  {name:34s} ", f"{preset.description.split(':')[0]}{sizes}", width))
    return 0


#: Most characters of one description ``list`` prints (wrapped; the rest is counted, not shown).
LIST_TEXT = 2000


def _wrapped(head: str, text: str, width: int) -> str:
    """``head`` then ``text`` (:func:`error_line`: one line, printable, bounded) wrapped to ``width``
    columns, the continuation lines indented under the text; on a terminal too narrow for 30 columns
    of text beside ``head`` (or a long name), the text goes under it, indented by 4."""
    head, line = error_line(head), error_line(text, LIST_TEXT)  # a name comes from a file name: sanitised too
    if width - len(head) >= 30:
        return textwrap.fill(line, width=width, initial_indent=head, subsequent_indent=" " * len(head),
                             break_on_hyphens=False)
    body = textwrap.fill(line, width=max(width, 34), initial_indent="    ", subsequent_indent="    ",
                         break_on_hyphens=False)
    return f"{head.rstrip()}\n{body}" if body else head.rstrip()


#: Problems printed per file by ``validate`` (a file of 100,000 unknown keys gives 50 lines and a count).
MAX_PROBLEM_LINES = 50


def cmd_validate(args) -> int:
    from .config.scenario import validate_file

    bad = 0
    for f in args.files:
        problems = validate_file(f)
        if problems:
            bad += 1
            for line in problems[:MAX_PROBLEM_LINES]:
                print(error_line(line), file=sys.stderr)
            if len(problems) > MAX_PROBLEM_LINES:
                print(printable(f"{f}: and {len(problems) - MAX_PROBLEM_LINES} more problems"), file=sys.stderr)
        else:
            print(printable(f"{f}: ok"))
    return 2 if bad else 0


def cmd_run(args) -> int:
    from . import __version__
    from .config.budget import check_run
    from .config.scenario import load_scenario
    from .sim.run_folder import write_run_folder
    from .sim.simulator import Simulator

    _need_extras(args)  # before anything runs: not a traceback after the whole simulation
    overrides = {} if args.duration is None else {"sim__duration": args.duration}
    scenario = load_scenario(args.scenario, **overrides)
    out = args.out or Path("runs") / slug(scenario.name)
    steps = scenario.sim.steps
    every = args.record_every or max(1, steps // 4000)
    check_run(scenario, args.envs, steps // every + 2)  # before anything is built: --envs x the recording
    _folder("--out", out)
    for flag, path in (("--plot", args.plot), ("--animate", args.animate), ("--html", args.html),
                       ("--rerun", args.rerun)):
        if path is not None:
            _folder(flag, path.parent)
    from .compiled import step_cache_is_cold

    cold = step_cache_is_cold() and not args.quiet  # a fresh install: say why nothing moves for a while
    if cold:
        kinds = " + ".join(dict.fromkeys(g.oscillator for g in scenario.robots))
        print(printable(f"swarmsearch: compiling the step for {kinds} (first run only; later runs load it from "
                        f"numba's cache) ..."), end="", file=sys.stderr, flush=True)
        t_compile = time.perf_counter()
        from .sim.warm import warm

        warm(scenario, args.envs, args.seed)  # the build and a step compile what the run calls, on two cores
    sim = Simulator(scenario, n_envs=args.envs, seed=args.seed)
    if cold:
        print(f" {time.perf_counter() - t_compile:.0f} s", file=sys.stderr, flush=True)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    traj = sim.run(steps, record_every=every, progress=not args.quiet and sys.stderr.isatty())
    wall = time.perf_counter() - t0
    # every file through a temporary file and os.replace: a full disk leaves no truncated file
    summary = write_run_folder(out, sim, traj, seed=args.seed, record_every=every, wall_time=wall,
                               version=__version__)
    if args.plot:
        from .environment.render import plot_run

        args.plot.parent.mkdir(parents=True, exist_ok=True)
        with replacing(args.plot) as tmp:
            plot_run(sim, traj, tmp)
    written = [out / "trajectory.npz", out / "summary.json"] + ([args.plot] if args.plot else [])
    if args.animate:
        from .environment.animation import write_gif

        args.animate.parent.mkdir(parents=True, exist_ok=True)
        with replacing(args.animate) as tmp:
            write_gif(sim, traj, tmp)
        written.append(args.animate)
    if args.html:
        from .replay import write_page

        written.append(write_page(out, args.html))
    if args.rerun:
        from .rerun_log import write_recording

        written.append(write_recording(out, args.rerun))
    _print_report(sim, summary, written)
    return 0


def _need_extras(args) -> None:
    """Fail naming the flag when ``--plot`` or ``--animate`` is given and the ``plot`` extra
    (matplotlib, and pillow for a GIF) cannot be imported, or ``--rerun`` and the ``rerun`` extra
    (rerun-sdk)."""
    import importlib

    if getattr(args, "rerun", None) is not None:
        from .rerun_log import rerun_missing

        why = rerun_missing()
        if why is not None:
            raise UsageError(f"--rerun: needs rerun-sdk, which cannot be imported ({why}); "
                             f"pip install \"swarmsearch[rerun]\"")

    for flag, given, modules in (("--plot", args.plot, ("matplotlib",)),
                                 ("--animate", args.animate, ("matplotlib", "PIL"))):
        if given is None:
            continue
        for module in modules:
            try:
                importlib.import_module(module)
            except Exception as exc:  # ImportError, or a broken install
                raise UsageError(f"{flag}: needs {'pillow' if module == 'PIL' else module}, which cannot be "
                                 f"imported ({type(exc).__name__}); pip install \"swarmsearch[plot]\"") from None


def _folder(flag: str, path: Path) -> None:
    """Fail naming ``flag`` when a file stands where the folder ``path`` (or one above it) would be
    (checked before any work; nothing is created)."""
    for p in (path, *path.parents):
        if p.exists():
            if not p.is_dir():
                raise UsageError(f"{flag}: {printable(p)}: a file is in the way of this folder")
            return


def _robot_list(robots: list[int]) -> str:
    """``0-5`` for a run of robots, ``0, 2`` otherwise."""
    if len(robots) > 2 and robots == list(range(robots[0], robots[-1] + 1)):
        return f"{robots[0]}-{robots[-1]}"
    return ", ".join(str(n) for n in robots)


def _num(v, fmt: str = "{:.1f}") -> str:
    return "–" if v is None else fmt.format(v)


def _patrol_line(p: dict) -> str:
    """One env's patrol metrics, one line."""
    return (f"patrol of {len(p['points'])} points: idleness mean {_num(p['idleness_mean'])} s, worst "
            f"{_num(p['idleness_worst'])} s; {sum(p['visits'])} visits, interval {_num(p['interval_mean'])} s, "
            f"CV {_num(p['interval_cv'], '{:.2f}')}")


def _intruder_text(r: dict) -> str:
    """``watching (dwell 5 s) 3/100 = 0.03 [0.01, 0.08]``."""
    if not r["attempts"]:
        return f"{r['strategy']} (dwell {r['dwell']:g} s): run too short"
    lo, hi = r["ci95"]
    return (f"{r['strategy']} (dwell {r['dwell']:g} s) {r['detected']}/{r['attempts']} = {r['probability']:.2f} "
            f"[{lo:.2f}, {hi:.2f}]")


#: Envs reported one by one by ``run`` (the rest in one line; every env is in summary.json).
REPORT_ENVS = 16


def _print_report(sim, s: dict, written: list[Path]) -> None:
    """What the run did: the team, coverage, and per env which targets were found, when, by whom, how
    many robots knew and when all knew, and the bounces."""
    from .environment.animation import robot_labels

    sc = sim.scenario
    print(f"{printable(s['scenario'])}: {s['n_robots']} robot(s) x {s['n_envs']} env(s), {s['steps']} steps of "
          f"{s['dt']:g} s = {s['duration']:g} s simulated in {s['wall_time_s']:.1f} s")
    labels = robot_labels(sim)
    team = []
    for g, sl in zip(sc.robots, sim.group_slices):
        what = f"{g.count} {g.oscillator} (robot{'s' if g.count > 1 else ''} {_robot_list(list(range(sl.start, sl.stop)))}"
        cells = getattr(g, "cells", 1)
        if g.oscillator == "hyperchaos" and cells > 1:  # the paper's robot: the network inside each robot
            what += f", {'each ' if g.count > 1 else ''}a {cells}-cell network coupled on {sc.coupling.component}, " \
                    f"D = {sc.coupling.strength:g}"
        elif g.oscillator == "hyperchaos" and g.count > 1 and sc.coupling.strength:
            over = "the live radio graph" if sc.coupling.graph == "comms" else f"a {sc.coupling.graph} graph" \
                if isinstance(sc.coupling.graph, str) else "an edge list"
            what += f", one cell each, coupled on {sc.coupling.component} across robots over {over}, " \
                    f"D = {sc.coupling.strength:g}"
        team.append(what + ")")
    radio = f"; radio range {sc.comms.range:g} m" if sc.comms.range > 0 else "; no radio"
    print(f"  team: {', '.join(team)}{radio}")
    d = sim.discovery
    coverage = sim.coverage
    found_by_env: dict[int, dict[int, int]] = {}
    for ev in sim.events:
        if ev["kind"] == "found":
            found_by_env.setdefault(ev["env"], {})[ev["target"]] = ev["robot"]
    for e in range(min(sim.n_envs, REPORT_ENVS)):
        head = f"  env {e}: " if sim.n_envs > 1 else "  "
        print(f"{head}coverage {coverage[e]:.1%} of {s['free_area']:.1f} m2 free space "
              f"({s['free_cells']} cells of {s['cell_size']:g} m)")
        if d.n_targets:
            found_by = found_by_env.get(e, {})
            print(f"{head}targets found: {int(d.found[e].sum())}/{d.n_targets}")
            for k in range(d.n_targets):
                x, y = d.centres[k]
                motion = sc.targets[k].motion
                moving = motion is not None and motion.kind != "static"
                start = f"{motion.kind.replace('_', ' ')} from" if moving else "at"
                what = f"    target {k} {start} ({x:g}, {y:g}){', hidden' if d.hidden[k] else ''}: "
                if not d.found[e, k]:
                    print(what + f"not found in {s['duration']:g} s")
                    continue
                n = found_by[k]
                knew = int(d.known[e, :, k].sum())
                all_knew = d.all_known_time[e, k]
                when_all = f"all by t = {all_knew:.1f} s" if np.isfinite(all_knew) else "not all by the end"
                where = "at ({:.1f}, {:.1f}) ".format(*d.found_position[e, k]) if moving else ""
                print(what + f"found {where}at t = {d.found_time[e, k]:.1f} s by robot {n} ({labels[n]}); "
                      f"{knew}/{sim.n_robots} robots knew, {when_all}")
        by_wall = s["envs"][e]["bounces"]["by_wall"]
        walls = f" ({', '.join(f'{name} {n}' for name, n in by_wall.items())})" if len(by_wall) > 1 else ""
        print(f"{head}bounces off walls and obstacles: {int(sim.bounces[e].sum())}{walls}, "
              f"mean path length {float(sim.path_length[e].mean()):.1f} m")
        if "patrol" in s["envs"][e]:
            print(f"{head}{_patrol_line(s['envs'][e]['patrol'])}")
    if s.get("intruders"):
        print("  intruders detected: " + "; ".join(_intruder_text(r) for r in s["intruders"]))
    if sim.n_envs > REPORT_ENVS:
        print(f"  ... and {sim.n_envs - REPORT_ENVS} more envs: coverage {coverage.mean():.1%} on average "
              f"({coverage.min():.1%} to {coverage.max():.1%}); every env in summary.json")
    print(printable(f"  wrote {', '.join(str(p) for p in written)}"))


def cmd_chaos(args) -> int:
    from .config.budget import limit
    from .dynamics.chaos import chaos_report, format_report

    steps = (args.transient + args.total) / args.dt
    if steps > limit("steps"):
        raise UsageError(f"--total: (--transient {args.transient:g} s + --total {args.total:g} s) / --dt {args.dt:g} "
                         f"s is {steps:.3g} steps, over the limit of {limit('steps'):g} (SWARMSEARCH_MAX_STEPS)")
    if args.cells is not None and args.cells > limit("coupled_cells"):
        raise UsageError(f"--cells: a network of {args.cells} cells, over the limit of {limit('coupled_cells'):g} "
                         "(SWARMSEARCH_MAX_COUPLED_CELLS)")
    from .dynamics.chaos import UntrustedIntegration

    try:
        report = chaos_report(args.oscillator, dict(args.param), cells=args.cells, dt=args.dt,
                              t_transient=args.transient, t_total=args.total)
    except UntrustedIntegration as e:  # named by the flags, not by chaos_report's arguments
        text = str(e)
        for name, flag in (("t_total:", "--total:"), ("dt:", "--dt:"), ("params.cells:", "--param cells:"),
                           ("cells:", "--cells:")):
            if text.startswith(name):
                text = flag + text[len(name):]
                break
        raise UsageError(text.replace("t_transient ", "--transient ").replace("t_total ", "--total ")) from None
    print(json.dumps(report, indent=2) if args.json else format_report(report))
    return 0


def cmd_bench(args) -> int:
    from .bench.cli import cmd_bench as _cmd_bench

    return _cmd_bench(args)


def cmd_tune(args) -> int:
    from .config.scenario import load_scenario
    from .tune import format_table, tune, write_preset

    scenario = load_scenario(args.scenario, **({} if args.dt is None else {"sim__dt": args.dt}))
    if args.out is not None:  # checked before tuning, not after it
        if args.out.is_dir():
            raise UsageError(f"--out: {printable(args.out)}: is a directory (expected a .toml file)")
        _folder("--out", args.out.parent)
    from .config.presets import load_preset

    start = None if args.start is None else load_preset(args.start)
    result = tune(scenario, args.planner, start=start, budget=args.budget, seeds=args.seeds, robots=args.robots,
                  duration=args.duration, objective=args.objective, seed=args.seed, params=dict(args.param),
                  executor=args.executor, workers=args.workers, scheduler=args.scheduler, name=args.name)
    print(format_table(result))
    if result.best is None:
        print("tune: no candidate satisfied the chaos constraint", file=sys.stderr)
        return 1
    out = args.out or Path("runs") / "tune" / f"{slug(result.best.name)}.toml"
    command = "swarmsearch tune " + " ".join(sys.argv[2:]) if sys.argv[1:2] == ["tune"] else "swarmsearch tune"
    write_preset(result, out, command)
    print(printable(f"best: {result.best.description}"))
    print(printable(f"wrote {out}"))
    return 0


def cmd_view(args) -> int:
    from .replay import write_page

    run_dir = args.run_dir if args.run_dir.name else args.run_dir.resolve()  # "." has no name
    if args.out is None and not run_dir.name:  # "/": no page can go beside it
        raise UsageError(f"view: RUN_DIR: {printable(run_dir)} has no name to name the page after; give --out")
    out = args.out or run_dir.with_name(f"{run_dir.name}.html")
    _folder("--out", out.parent)
    print(printable(str(write_page(run_dir, out))))
    return 0


COMMANDS = {"list": cmd_list, "validate": cmd_validate, "run": cmd_run, "chaos": cmd_chaos, "bench": cmd_bench,
            "view": cmd_view,
            "tune": cmd_tune}


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (0 ok, 1 some jobs failed, 2 bad input)."""
    try:
        args = build_parser().parse_args(argv)
        return COMMANDS[args.command](args)
    except SwarmsearchError as exc:
        print(error_line(f"swarmsearch: error: {_one_line(exc)}"), file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader left (`swarmsearch list | head`): stop quietly, as a killed pipe does
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # nothing more is flushed into the pipe
        return 128 + 13
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(error_line(f"swarmsearch: error: {where}{exc.strerror or _one_line(exc)}"), file=sys.stderr)
        return 2
    except (MemoryError, RecursionError, OverflowError) as exc:  # a last guard: budgets are checked before
        print(error_line(f"swarmsearch: error: {type(exc).__name__}: {_one_line(exc)}"), file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # Ctrl-C; bench's Stopped (SIGTERM or SIGINT) carries 128 + its signal
        print(f"swarmsearch: {exc or 'interrupted'}", file=sys.stderr)
        return getattr(exc, "exit_code", 130)


def _one_line(exc: Exception) -> str:
    return " ".join(str(exc).split("\n")[0].split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
