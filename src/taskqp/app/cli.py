"""Command line: a thin layer over the Python API.

    taskqp run [SCENARIO] [--tasks FILE] [--solver NAME] [--dt S] [--duration S] [--out DIR]
               [--view] [--budget US]
    taskqp compare [SCENARIO] --tasks A B ... [--out DIR]
    taskqp report [--quick] [--out DIR] [--jobs N]
    taskqp sweep [--scenes N] [--seed S] [--robots R ...] [--tasks FILE] [--scene K]
"""

from __future__ import annotations

import argparse
import contextlib
import math
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..errors import ConfigError, TaskqpError
from .files import atomic, commit, temporary, writable_dir, write_json

DEFAULT_SCENARIO = "paper_iiwa14"
#: metrics.BUDGET in microseconds (the parser is built before any command imports metrics)
BUDGET_US = 1000.0
# the sweep's default robots: the paper's, one with collision primitives, two whose capsules
# are fitted to collision meshes (any example-robot-data arm works: taskqp.robot.erd_arms())
SWEEP_ROBOTS = ("iiwa14", "panda", "ur5_robot", "xarm7")
# the plants of app/plant.py (named here so that --help does not load Pinocchio; a test checks)
PLANTS = ("kinematic", "mujoco")
DEFAULT_TASKS = "qp"


def _positive(name: str, unit: str = "seconds"):
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{name} = {text!r}: expected a number of {unit}") from None
        if not (v > 0 and v < float("inf")):
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: expected a positive number "
                                             f"of {unit}")
        return v
    return parse


def _share(option: str):
    """A parser of a share in [0, 1] for ``option`` (``--moving``, ``--fold``, ``--pose``)."""
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not 0.0 <= v <= 1.0:
            raise argparse.ArgumentTypeError(f"{option} = {text!r}: expected a share from 0 "
                                             "to 1")
        return v
    return parse


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="taskqp", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    run = sub.add_parser("run", help="simulate one stack in one scenario")
    run.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO,
                     help=f"scenario name or file (default {DEFAULT_SCENARIO})")
    run.add_argument("--tasks", default=DEFAULT_TASKS,
                     help=f"task stack name or file (default {DEFAULT_TASKS})")
    run.add_argument("--solver", help="QP solver: daqp (default), proxqp, osqp, ...")
    run.add_argument("--dt", type=_positive("--dt"), help="control period [s]")
    run.add_argument("--duration", type=_positive("--duration"), help="run length [s]")
    run.add_argument("--out", default="out", help="output folder (default out/)")
    run.add_argument("--view", action="store_true", help="also stream live to a Rerun viewer")
    run.add_argument("--plant", default="kinematic", choices=PLANTS,
                     help="what the commands drive: the perfect integrator (default) or a "
                     "MuJoCo model of the robot (docs/reliability.md)")
    run.add_argument("--no-recording", action="store_true", help="write metrics.json only")
    run.add_argument("--budget", type=_positive("--budget", "microseconds"), default=BUDGET_US,
                     metavar="US",
                     help="the cycle-time budget [us] deadlines are counted against (default "
                     f"{BUDGET_US:.0f}: a 1 kHz loop)")
    _add_faults(run)
    run.add_argument("--set", action="append", default=[], metavar="CLASS.FIELD=VALUE",
                     help="change a task or constraint parameter, e.g. DynamicRepulsion.beta=3 "
                     "(repeatable; `taskqp list --tasks NAME` shows them)")
    cmp_ = sub.add_parser("compare", help="run several stacks and compare them")
    cmp_.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO)
    cmp_.add_argument("--tasks", nargs="+", required=True, help="stack names or files")
    cmp_.add_argument("--dt", type=_positive("--dt"))
    cmp_.add_argument("--duration", type=_positive("--duration"))
    cmp_.add_argument("--out", default="out/compare")
    cmp_.add_argument("--plant", default="kinematic", choices=PLANTS,
                      help="what the commands drive (see taskqp run --help)")
    _add_faults(cmp_)
    cmp_.add_argument("--set", action="append", default=[], metavar="CLASS.FIELD=VALUE",
                      help="change a parameter in every stack that has it (repeatable)")
    rep = sub.add_parser("report", help="the paper reproduction page and its figures")
    rep.add_argument("--quick", action="store_true",
                     help="short runs (coarser step, fewer variations): checks the pipeline")
    rep.add_argument("--out", default="docs", help="output folder (default docs/)")
    rep.add_argument("--jobs", type=int, help="worker processes (default: one per core)")
    sw = sub.add_parser("sweep", help="a stack over many seeded random scenes")
    sw.add_argument("--scenes", type=int, default=50, help="number of scenes (default 50)")
    sw.add_argument("--seed", type=int, default=0, help="seed of the scene generator")
    sw.add_argument("--robots", nargs="+", default=list(SWEEP_ROBOTS),
                    help="robots, taken in turn (default " + " ".join(SWEEP_ROBOTS) + ")")
    sw.add_argument("--tasks", default=DEFAULT_TASKS, help="task stack name or file")
    sw.add_argument("--solver", help="QP solver override")
    sw.add_argument("--dt", type=_positive("--dt"), default=0.01, help="control period [s]")
    sw.add_argument("--duration", type=_positive("--duration"),
                    help="run length [s] (default: one turn of each scene's circle)")
    sw.add_argument("--moving", type=_share("--moving"), default=0.0,
                    help="share of obstacles that move, 0 to 1 (default 0): constant "
                         "velocities up to 0.5 m/s, half aimed at the arm")
    sw.add_argument("--fold", type=_share("--fold"), default=0.0,
                    help="share of scenes whose reference folds the arm into itself "
                         "(a line to a point beside one of its own links), 0 to 1")
    sw.add_argument("--pose", type=_share("--pose"), default=0.0,
                    help="share of scenes whose stack also holds the tool's orientation, "
                         "0 to 1")
    sw.add_argument("--engine", default="processes", choices=("processes", "dask"),
                    help="where the scenes run: a local process pool (default) or Dask "
                    "distributed (a local cluster on 127.0.0.1, or --scheduler)")
    sw.add_argument("--scheduler", metavar="ADDRESS",
                    help="run the scenes on the Dask scheduler at ADDRESS (tcp://host:8786)")
    for flag, what in (("--tls-ca-file", "the CA certificate(s)"),
                       ("--tls-cert", "this client's certificate"),
                       ("--tls-key", "this client's private key")):
        sw.add_argument(flag, metavar="PEM", help=f"{what} for a tls:// --scheduler")
    sw.add_argument("--plant", default="kinematic", choices=PLANTS,
                    help="what every scene's commands drive (see taskqp run --help)")
    _add_faults(sw)
    sw.add_argument("--vary", action="append", default=[], metavar="DIMENSION=V1,V2,...",
                    help="each scene draws one of these values (replacing --plant or that "
                         "fault option), and the sweep writes a table per dimension: plant, "
                         "latency, missed, joint_noise, obstacle_rate (none: exact), "
                         "obstacle_delay, obstacle_noise; repeat for more dimensions")
    sw.add_argument("--jobs", type=int, help="worker processes (default: one per core)")
    sw.add_argument("--scene", type=int, metavar="INDEX",
                    help="rerun one scene alone and write its recording too")
    sw.add_argument("--only", type=int, nargs="+", metavar="INDEX",
                    help="run only these scenes of the sweep (e.g. the ones that failed), "
                         "each as the full sweep draws it")
    sw.add_argument("--out", default="out/sweep", help="output folder (default out/sweep)")
    lst = sub.add_parser("list", help="list scenarios, task stacks, robots and solvers")
    lst.add_argument("--tasks", help="list this stack's parameters (for --set) instead")
    return p


def _add_faults(p: argparse.ArgumentParser) -> None:
    """The fault options (app/faults.py) of run, compare and sweep."""
    g = p.add_argument_group("faults (docs/reliability.md; the judges always see the truth)")
    g.add_argument("--latency", type=int, default=0, metavar="CYCLES",
                   help="the plant receives each command this many cycles late")
    g.add_argument("--missed", type=float, default=0.0, metavar="SHARE",
                   help="share of cycles whose command never arrives (the plant keeps the last)")
    g.add_argument("--joint-noise", type=float, default=0.0, metavar="RAD",
                   help="standard deviation of the noise on each measured joint position")
    g.add_argument("--obstacle-rate", type=float, metavar="HZ",
                   help="obstacles seen by a camera at this rate (their twist estimated)")
    g.add_argument("--obstacle-delay", type=float, default=0.0, metavar="S",
                   help="how old each camera frame is when it arrives")
    g.add_argument("--obstacle-noise", type=float, default=0.0, metavar="M",
                   help="standard deviation of the noise on each seen obstacle position")
    g.add_argument("--jump", type=float, nargs=3, metavar=("DX", "DY", "DZ"),
                   help="the reference moves by this much [m] at --jump-time")
    g.add_argument("--jump-time", type=float, default=0.0, metavar="S")
    g.add_argument("--fault-seed", type=int, default=0, help="seed of the faults' random draws")


def _faults(args: argparse.Namespace) -> Any:
    """The Faults of the command line (validated there: one line for a bad value)."""
    from .faults import Faults

    return Faults(latency=args.latency, missed=args.missed, joint_noise=args.joint_noise,
                  obstacle_rate=args.obstacle_rate, obstacle_delay=args.obstacle_delay,
                  obstacle_noise=args.obstacle_noise,
                  jump=None if args.jump is None else tuple(args.jump),
                  jump_time=args.jump_time, seed=args.fault_seed)


def _unavoidable_part(m: dict[str, Any]) -> str:
    """", unavoidable N" of the summary, and how many the controller saw through faults."""
    n, seen = m.get("unavoidable_cycles", 0), m.get("unavoidable_cycles_seen", 0)
    if seen != n:
        return f", unavoidable {n} of the {seen} the controller saw through the faults"
    return f", unavoidable {n}" if n else ""


def _fault_flags(args: argparse.Namespace) -> list[str]:
    """The fault options given, as they were typed (for the sweep's command line): those
    whose value is not the default of :class:`~taskqp.app.faults.Faults`."""
    from .faults import Faults

    none = Faults()
    out = []
    for flag, name in (("--latency", "latency"), ("--missed", "missed"),
                       ("--joint-noise", "joint_noise"), ("--obstacle-rate", "obstacle_rate"),
                       ("--obstacle-delay", "obstacle_delay"),
                       ("--obstacle-noise", "obstacle_noise"), ("--jump-time", "jump_time"),
                       ("--fault-seed", "seed")):
        value = getattr(args, flag[2:].replace("-", "_"))
        if value != getattr(none, name):
            out.append(f"{flag} {value:g}")
    if args.jump is not None:
        out.append("--jump " + " ".join(f"{v:g}" for v in args.jump))
    return out


def _security(args: argparse.Namespace) -> Any:
    """Dask's TLS settings from --tls-ca-file, --tls-cert and --tls-key (None without)."""
    files = {"--tls-ca-file": args.tls_ca_file, "--tls-cert": args.tls_cert,
             "--tls-key": args.tls_key}
    if not any(files.values()):
        return None
    for flag, path in files.items():
        if path is None or not Path(path).is_file():
            raise ConfigError(flag, path, "a PEM file (TLS needs all three: --tls-ca-file, "
                              "--tls-cert, --tls-key)")
    from distributed.security import Security

    return Security(tls_ca_file=args.tls_ca_file, tls_client_cert=args.tls_cert,
                    tls_client_key=args.tls_key, require_encryption=True)


def _settings(items: Sequence[str]) -> dict[str, Any]:
    """``["A.b=3", ...]`` -> ``{"A.b": 3}``; values are Python literals, else strings."""
    import ast

    out: dict[str, Any] = {}
    for text in items:
        name, sep, value = text.partition("=")
        if not sep or "." not in name:
            raise ConfigError("--set", text, "CLASS.FIELD=VALUE, e.g. DynamicRepulsion.beta=3")
        try:
            out[name.strip()] = ast.literal_eval(value.strip())
        except (ValueError, SyntaxError):
            out[name.strip()] = value.strip()
    return out


def _mm(v: float) -> str:
    return f"{1e3 * v:7.2f} mm"


def summary(m: dict[str, Any]) -> str:
    te, jl, ct = m["tracking_error"], m["joint_limits"], m["cycle_time_us"]
    act = m["activation"]["first_time"]
    lines = [
        f"{m['scenario']} / {m['stack']}  (mode {m['mode']}, solver {m['solver']}, "
        f"dt {m['dt'] * 1e3:g} ms, {m['steps']} steps)",
        f"  tracking error   max {_mm(te['max'])}   rms {_mm(te['rms'])}   "
        f"final {_mm(te['final'])}",
        "                   before the first activation"
        + (f" (t = {act:.3f} s)" if act is not None else " (never)")
        + f": max {_mm(te['max_before_activation'])}",
        f"  tool frame       turned up to {math.degrees(m['ee_orientation_drift']):.2f} deg "
        "from its start orientation",
        f"  {'obstacle':<16} {'min S':>8} {'min clearance':>15}   collisions",
    ]
    for o in m["obstacles"]:
        iv = o["collision_intervals"]
        col = ", ".join(f"{a:.3f}-{b:.3f} s" for a, b in iv) if iv else "none"
        lines.append(f"  {o['name']:<16} {o['min_pseudo_distance']:8.3f} "
                     f"{_mm(o['min_clearance']):>15}   {col}")
    mj = m.get("judges", {}).get("meshes")
    if mj is not None:
        lines.append(f"  {'meshes':<16} {'':>8} "
                     f"{_mm(min(o['min_clearance_meshes'] for o in m['obstacles'])):>15}   "
                     + ("COLLIDED" if m["collided_meshes"] else "none")
                     + f"   (the URDF's collision meshes, within {1e3 * mj['tolerance']:.3f} mm)")
    sc = m.get("self_collision")
    if sc is not None and sc["pairs"]:
        iv = sc["collision_intervals"]
        lines.append(
            f"  {'self':<16} {'':>8} {_mm(sc['min_clearance']):>15}   "
            + (", ".join(f"{a:.3f}-{b:.3f} s" for a, b in iv) if iv else "none")
            + f"   ({sc['pairs']} capsule pairs, closest {' / '.join(sc['closest_pair'])}"
            + ("" if sc["margin"] is None else f", margin {1e3 * sc['margin']:g} mm") + ")")
    lines += [
        f"  links            {m.get('link_geometry', '?')}",
        f"  joint limits     position excess {jl['max_position_excess']:.4f} rad   "
        f"velocity up to {jl['max_velocity_ratio']:.2f} x limit   "
        f"max accel {m['max_joint_acceleration']:.0f} rad/s^2",
        *_jerk_line(m.get("jerk")),
        *_plant_lines(m.get("plant")),
        *_fault_line(m.get("faults")),
        f"  cycle time       median {ct['median']:.0f} us   p99 {ct['p99']:.0f} us   "
        f"infeasible cycles {m['infeasible_cycles']} (degraded {m['degraded_cycles']}"
        + _unavoidable_part(m) + ")",
        f"  deadlines        p99.9 {ct['p99_9']:.0f} us   max {ct['max']:.0f} us   "
        f"{ct['over_budget']} cycles over the {ct['budget']:.0f} us budget, "
        f"{ct['over_period']} over the period"
        + ("" if ct.get("time_limit") is None else
           f", {ct['late']} cut at the {ct['time_limit']:.0f} us time limit"),
        "  output guard     " + ("off (this stack sends its commands unchecked)"
                                 if m.get("guard") is None else
                                 f"corrected {m['guard']['corrected_cycles']} cycles"),
        f"  collided         {'YES' if m['collided'] else 'no'}"
        + ("" if mj is None else " (judged on the capsules and on the meshes)"
           if m["collided"] == m["collided_meshes"] else
           f" by the capsules, {'YES' if m['collided_meshes'] else 'no'} by the meshes")
        + ("" if not m["collided"] or m.get("collided_avoidable", True) else
           ", only after unavoidable cycles (an obstacle faster than the limits let the arm "
           "retreat)")
        + ("" if not m.get("self_collided") else "; SELF-COLLIDED"),
    ]
    return "\n".join(lines)


def _fault_line(f: dict[str, Any] | None) -> list[str]:
    """The summary's line on the run's faults (none without)."""
    if not f:
        return []
    parts = []
    if f["latency"]:
        parts.append(f"commands {f['latency']} cycles late")
    if f["missed"]:
        parts.append(f"{f['missed_cycles']} cycles missed")
    if f["joint_noise"]:
        parts.append(f"joint noise {1e3 * f['joint_noise']:g} mrad")
    if f["obstacle_rate"] is not None:
        parts.append(f"obstacles seen at {f['obstacle_rate']:g} Hz, {1e3 * f['obstacle_delay']:g}"
                     f" ms late, {1e3 * f['obstacle_noise']:g} mm noise")
    if f["jump"] is not None:
        parts.append(f"reference jumps by {[round(v, 3) for v in f['jump']]} m at "
                     f"{f['jump_time']:g} s")
    return ["  faults           " + "; ".join(parts)]


def _plant_lines(p: dict[str, Any] | None) -> list[str]:
    """The summary's lines on a physics plant (none for the kinematic one)."""
    if p is None or p.get("name") != "mujoco":
        return []
    vt, tq, jd = p.get("velocity_tracking"), p.get("torque"), p["judge"]
    lines = [f"  plant            MuJoCo, {p['timestep'] * 1e3:g} ms steps, joint loops of "
             f"{p['bandwidth_hz']:g} Hz"
             + ("" if vt is None else f"; measured q_dot off the command by up to "
                f"{vt['max']:.3f} rad/s (rms {vt['rms']:.4f})")
             + ("" if tq is None else f"; {tq['saturated_cycles']} cycles at a torque limit")]
    least = [o["min_distance"] for o in jd["obstacles"] if o["min_distance"] is not None]
    lines.append(
        "  MuJoCo's judge   "
        + (f"least distance {_mm(min(least)).strip()}" if least else
           f"nothing within {_mm(p['contact_margin']).strip()}")
        + ("   COLLIDED" if jd["collided"] else "   no collision")
        + ("   agrees with taskqp's" if jd["agrees"] else
           f"   DISAGREES with taskqp's (by more than {_mm(jd['tolerance']).strip()})"))
    return lines


def _jerk_line(j: dict[str, Any] | None) -> list[str]:
    """The summary's line on the commands' jerk (none for metrics written before it)."""
    if j is None:
        return []
    line = f"  commands         max jerk {j['max']:.0f} rad/s^3"
    if j["limit"] is not None:
        line += (f" (limit {_limit(j['limit'])}: {j['cycles_over_limit']} cycles over, "
                 f"{j['relaxed_cycles']} relaxed for a barrier or limit)")
    return [line]


def _limit(value: float | list[float]) -> str:
    """A limit of metrics.json (one, or one per joint) for the summary."""
    if isinstance(value, list):
        return f"{min(value):.0f}" if len(set(value)) == 1 else "/".join(f"{v:.0f}" for v in value)
    return f"{value:.0f}"


def cmd_run(args: argparse.Namespace) -> int:
    from . import precompile

    precompile.start_if_cold()  # the first run after an install: the helper starts now
    from .config import load_scenario, load_stack
    from .metrics import compute_metrics
    from .recording import Recorder
    from .simulate import simulate

    out = writable_dir("--out", args.out)  # before the run, not after it
    faults = _faults(args)
    sc = load_scenario(args.scenario, dt=args.dt, duration=args.duration)
    st = load_stack(args.tasks, sc, solver=args.solver).configure(_settings(args.set))
    rrd = out / "recording.rrd"
    rec = None
    tmp_rrd = temporary(rrd)
    if not args.no_recording or args.view:
        rec = Recorder(None if args.no_recording else tmp_rrd, sc.name, st.name, live=args.view)
    print(f"taskqp: running {sc.name} with {st.name} ({sc.steps} cycles)", file=sys.stderr)
    stop = _StopFlag()
    with stop.installed():
        res = simulate(sc, st, on_chunk=rec.chunk if rec else None,
                       progress=sys.stderr.isatty(), should_stop=stop, announce=True,
                       compute_metrics=False, plant=args.plant, faults=faults)
    res.metrics = compute_metrics(res, budget=1e-6 * args.budget)
    if rec is not None:
        rec.close()
        if not args.no_recording:
            commit(tmp_rrd, rrd)
    write_json(out / "metrics.json", res.metrics)
    print(summary(res.metrics))
    wrote = [str(out / "metrics.json")] + ([] if args.no_recording else [str(rrd)])
    print(f"  wrote            {', '.join(wrote)}")
    if not args.no_recording:
        print(f"  view with        rerun {rrd}")
    if res.interrupted:
        print(f"taskqp: interrupted by {stop.name} after {len(res.qdot)} of {sc.steps} cycles; "
              "the outputs above hold what was run", file=sys.stderr)
        return 128 + stop.signum
    return 0


class _StopFlag:
    """SIGINT and SIGTERM end the run at the next cycle boundary, so that the recording and
    metrics.json are still written whole (a second signal stops at once)."""

    def __init__(self) -> None:
        self.signum = 0
        self.name = ""

    def __call__(self) -> bool:
        return self.signum != 0

    def _handle(self, signum: int, _frame: object) -> None:
        if self.signum:
            raise KeyboardInterrupt
        self.signum, self.name = signum, signal.Signals(signum).name

    @contextlib.contextmanager
    def installed(self):
        old = {s: signal.signal(s, self._handle) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            yield self
        finally:
            for s, h in old.items():
                signal.signal(s, h)


def cmd_compare(args: argparse.Namespace) -> int:
    from . import precompile

    precompile.start_if_cold()
    from .config import load_scenario, load_stack
    from .plots import compare_figure
    from .simulate import simulate

    out = writable_dir("--out", args.out)  # before the runs, not after them
    faults = _faults(args)
    sc = load_scenario(args.scenario, dt=args.dt, duration=args.duration)
    results = []
    settings = _settings(args.set)
    for name in args.tasks:
        st = load_stack(name, sc)
        st.configure({k: v for k, v in settings.items() if k in st.parameters()})
        print(f"taskqp: running {sc.name} with {st.name}", file=sys.stderr)
        results.append(simulate(sc, st, announce=True, plant=args.plant, faults=faults))
    fig = compare_figure(results, out / "compare.png")
    table = [
        ("stack", "mode", "max err", "rms err", "final", "min S", "min clear.", "collides with",
         "q excess", "v ratio", "median us"),
    ]
    for r in results:
        m = r.metrics
        hit = [o["name"] for o in m["obstacles"] if o["collision_intervals"]]
        table.append((
            m["stack"], m["mode"],
            f"{1e3 * m['tracking_error']['max']:.1f} mm",
            f"{1e3 * m['tracking_error']['rms']:.1f} mm",
            f"{1e3 * m['tracking_error']['final']:.2f} mm",
            f"{min((o['min_pseudo_distance'] for o in m['obstacles']), default=float('nan')):.2f}",
            f"{1e3 * min((o['min_clearance'] for o in m['obstacles']), default=math.nan):.1f} mm",
            ", ".join(hit) or "none",
            f"{m['joint_limits']['max_position_excess']:.3f} rad",
            f"{m['joint_limits']['max_velocity_ratio']:.2f}",
            f"{m['cycle_time_us']['median']:.0f}",
        ))
    widths = [max(len(row[i]) for row in table) for i in range(len(table[0]))]
    text = "\n".join("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True))
                     for row in table)
    print(text)
    write_json(out / "compare.json", [r.metrics for r in results])
    print(f"wrote {fig} and {out / 'compare.json'}")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from .report import build

    writable_dir("--out", args.out)
    print(f"taskqp: building the reproduction report in {args.out}/"
          + (" (quick)" if args.quick else ""), file=sys.stderr)
    rep = build(args.out, quick=args.quick, jobs=args.jobs)
    print(f"wrote {rep.page}, {rep.data} and {len(rep.figures)} figures in "
          f"{rep.figures[0].parent} ({rep.runs} runs)")
    if rep.failed:
        print(f"taskqp: {len(rep.failed)} runs failed and are shown as errors on the page: "
              + ", ".join(rep.failed), file=sys.stderr)
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from ..robot import load_robot
    from .config import resolve
    from .sweep import specs, sweep
    from .sweep.dimensions import check, parse_vary
    from .sweep.scenes import SceneSpec

    if args.scenes < 1:
        raise ConfigError("--scenes", args.scenes, "at least 1 scene")
    faults = _faults(args)
    vary = parse_vary(args.vary)
    check(vary, faults)
    resolve("tasks", args.tasks)  # fail now, not in every worker
    for r in args.robots:
        load_robot(r)
    out = writable_dir("--out", args.out)
    if args.scene is not None:
        return _one_scene(SceneSpec(args.seed, args.scene, args.robots[args.scene
                                    % len(args.robots)], args.tasks, args.dt, args.duration,
                                    args.solver, args.moving, args.fold, args.pose,
                                    args.plant, faults, vary), out)
    command = " ".join(["taskqp sweep", f"--scenes {args.scenes}", f"--seed {args.seed}",
                        "--robots " + " ".join(args.robots), f"--tasks {args.tasks}",
                        f"--dt {args.dt:g}"] + ([f"--duration {args.duration:g}"]
                                                if args.duration else [])
                       + ([f"--solver {args.solver}"] if args.solver else [])
                       + ([f"--moving {args.moving:g}"] if args.moving else [])
                       + ([f"--fold {args.fold:g}"] if args.fold else [])
                       + ([f"--pose {args.pose:g}"] if args.pose else [])
                       + ([f"--plant {args.plant}"] if args.plant != "kinematic" else [])
                       + _fault_flags(args) + [f"--vary {v}" for v in args.vary]
                       + (["--only " + " ".join(str(i) for i in args.only)] if args.only else []))
    sp = specs(args.scenes, args.seed, args.robots, args.tasks, args.dt, args.duration,
               args.solver, args.moving, args.fold, args.pose, args.plant, faults, vary)
    if args.only:
        bad = [i for i in args.only if not 0 <= i < args.scenes]
        if bad:
            raise ConfigError("--only", bad[0], f"a scene index from 0 to {args.scenes - 1}")
        sp = [sp[i] for i in dict.fromkeys(args.only)]
    print(f"taskqp: {len(sp)} scenes" + (f" of {args.scenes}" if args.only else "")
          + f", {args.tasks} on {', '.join(args.robots)}", file=sys.stderr)
    def _term(signum: int, _frame: object) -> None:
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, _term)
    try:
        res = sweep(sp, out, jobs=args.jobs, command=command, engine=args.engine,
                    scheduler=args.scheduler, security=_security(args))
    except KeyboardInterrupt:
        print(f"taskqp: sweep interrupted; the scenes finished so far are in {out}/sweep.md",
              file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, old)
    print(res.table.split("\n\n", 1)[1] if "\n\n" in res.table else res.table)
    print(f"wrote {', '.join(str(p) for p in res.paths)}")
    return 0


def _one_scene(spec, out: Path) -> int:
    """``--scene K``: the scene of a sweep alone, with metrics.json and a recording."""
    from .recording import record
    from .simulate import simulate
    from .sweep import scene_stack
    from .sweep.scenes import InvalidScene, make_scene

    try:
        sc, drawn = make_scene(spec)
    except InvalidScene as exc:
        raise ConfigError(f"scene {spec.index}", spec.robot, f"a valid scene ({exc})") from None
    st = scene_stack(spec, sc, drawn)
    names = [str(n) for n in drawn["obstacles"]]
    print(f"taskqp: scene {spec.index} ({spec.robot}): {', '.join(names)}",
          file=sys.stderr)
    res = simulate(sc, st, progress=sys.stderr.isatty(), plant=spec.scene_plant(),
                   faults=spec.scene_faults())
    out.mkdir(parents=True, exist_ok=True)
    rrd = out / f"scene_{spec.index}.rrd"
    with atomic(rrd) as tmp:  # like `run`: a reader never sees half a recording
        record(res, tmp)
    write_json(out / f"scene_{spec.index}.json", res.metrics)
    print(summary(res.metrics))
    print(f"  wrote            {out / f'scene_{spec.index}.json'}, {rrd}")
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    from .config import available

    if args.tasks:
        from .config import load_scenario, load_stack

        st = load_stack(args.tasks, load_scenario())
        print(f"parameters of {st.name} (taskqp run --tasks {args.tasks} --set NAME=VALUE):")
        for k, v in st.parameters().items():
            text = "(" + ", ".join(f"{x:g}" for x in v) + ")" if hasattr(v, "tolist") else repr(v)
            print(f"  {k:<32} {text}")
        return 0
    from ..controllers import available_solvers
    from ..robot import BUILTIN, erd_names

    print("scenarios: " + ", ".join(available("scenarios")))
    print("tasks:     " + ", ".join(available("tasks")))
    print("robots:    " + ", ".join(sorted(BUILTIN)) + " (built in); example-robot-data: "
          + ", ".join(erd_names()) + "; or a URDF path")
    print("solvers:   " + ", ".join(available_solvers()))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        args = parser.parse_args(["run", *(argv or [])])
    try:
        if args.command == "run":
            return cmd_run(args)
        if args.command == "compare":
            return cmd_compare(args)
        if args.command == "report":
            return cmd_report(args)
        if args.command == "sweep":
            return cmd_sweep(args)
        return cmd_list(args)
    except TaskqpError as exc:
        print(f"taskqp: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("taskqp: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
