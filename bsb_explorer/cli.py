"""The `bsb-explorer` command: parses arguments and calls library functions, nothing more.

With `--json` every command prints exactly one JSON document on stdout; progress goes to stderr.
Bad input exits with status 2 and one line on stderr that names the argument.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

import numpy as np
import orjson
from pydantic import ValidationError

from . import registry
from .conditions import Op3Condition, ReducedCondition
from .family import resolve
from .models.op3 import LIMITS

EXIT_BAD_INPUT = 2


class BadInput(Exception):
    """A command-line value that fails validation; the message names the argument."""


def _emit(document: object, as_json: bool, text: Callable[[], str] | None = None) -> None:
    if as_json or text is None:
        sys.stdout.write(orjson.dumps(document, option=orjson.OPT_SERIALIZE_NUMPY).decode() + "\n")
    else:
        sys.stdout.write(text() + "\n")


def _condition(cls, fields: dict, flags: dict[str, str]):
    """Validate CLI values as a condition; a failure names the offending --flag."""
    try:
        return cls(**{k: v for k, v in fields.items() if v is not None})
    except ValidationError as err:
        first = err.errors()[0]
        field = str(first["loc"][0]) if first["loc"] else "?"
        raise BadInput(f"{flags.get(field, field)}: {first['msg']}") from None


def _flags(cls) -> dict[str, str]:
    """The --flag of each parameter of a condition type: its name with dashes."""
    return {n: "--" + n.replace("_", "-") for n in cls.model_fields if n != "model"}


def _progress_bar(description: str):
    """A tqdm bar on stderr driven by (done, total) callbacks."""
    from tqdm import tqdm

    bar = tqdm(total=1, desc=description, file=sys.stderr, leave=False)

    def update(done: int, total: int) -> None:
        bar.total = total
        bar.n = done
        bar.refresh()

    return bar, update


def _description(args: argparse.Namespace) -> str | None:
    """The op3 `description` of the arguments: --description, or the name of the file given with --urdf."""
    if args.urdf is None:
        return args.description
    if args.description is not None:
        raise BadInput("--urdf: give either --urdf or --description")
    from .models import op3_files

    try:
        return op3_files.register(args.urdf)
    except ValueError as err:
        raise BadInput(f"--urdf: {err}") from None


# --- commands --------------------------------------------------------------------------------------
def _point_condition(args: argparse.Namespace):
    """The condition of `solve` / `simulate` arguments, validated by its problem family."""
    family = registry.get(args.model)
    fields = {n: _description(args) if n == "description" else getattr(args, n) for n in family.parameters()}
    return _condition(family.condition, fields, _flags(family.condition))


def cmd_solve(args: argparse.Namespace) -> None:
    from . import engine

    result = engine.solve(_point_condition(args))
    result.pop("duals", None)  # thousands of multipliers, for warm starts only (`store.duals`)

    def text() -> str:
        v = result["velocity"]
        active = ", ".join(k for k, on in result["active"].items() if on) or "none"
        speed = f"{v:+.4f} m/s" if v is not None else "infeasible"
        return (f"BSB velocity {speed}  [{result['status']}, {result['iterations']} iterations, "
                f"{1e3 * result['solve_time_s']:.1f} ms]  active: {active}")

    _emit(result, args.json, text)


def cmd_sweep(args: argparse.Namespace) -> None:
    if args.model == "reduced":
        from .sweeps import sweep_reduced

        fields = {"torque_scale": args.torque_scale, "bos_scale": args.bos_scale, "direction": args.direction}
        condition = _condition(ReducedCondition, fields, _flags(ReducedCondition))
        if not 0.0 < args.mass_step <= 1.0:
            raise BadInput("--mass-step: must be in (0, 1] kg")
        bar, update = _progress_bar("sweep")
        with bar:
            sweep = sweep_reduced(condition.torque_scale, condition.bos_scale, condition.direction,
                                  args.mass_step, progress=update)
        keep = ("mass", "velocity", "success", "status", "active", "momentum_rates")
        document = {"condition": sweep["condition"], "summary": sweep["summary"],
                    "points": [{k: p[k] for k in keep} for p in sweep["points"]]}
        _emit(document, args.json, lambda: _format_summary([sweep["summary"] | sweep["condition"]]))
    else:
        from .sweeps_op3 import stored_sweep

        kind, value = ("basin", args.mass) if args.basin else ("height", args.step_length or 0.0)
        fields = {"mass": value if args.basin else 0.0, "step_length": 0.0 if args.basin else value,
                  "direction": args.direction, "description": _description(args), "limits": args.limits}
        condition = _condition(Op3Condition, fields, _flags(Op3Condition))
        if args.basin and args.mass is None:
            raise BadInput("--mass: a basin sweep needs the object mass")
        sweep = stored_sweep(kind, value, condition.direction, condition.description, db=args.db,
                             workers=args.workers, limits=condition.limits)
        keep = ("condition", "velocity", "success", "status", "active", "momentum_rates", "com_y")
        document = {k: v for k, v in sweep.items() if k not in ("points", "forward", "backward")}
        document["points"] = [{k: p.get(k) for k in keep} for p in sweep["points"]]
        _emit(document, True)


def cmd_table1(args: argparse.Namespace) -> None:
    from .problems.reduced_bsb import Discretisation
    from .sweeps import table1

    if args.n_ctrl < 4 or args.samples < 1:
        raise BadInput("--n-ctrl must be >= 4 and --samples >= 1")
    disc = Discretisation(n_ctrl=args.n_ctrl, samples_per_interval=args.samples)
    bar, update = _progress_bar("Table I")
    with bar:
        rows = table1(workers=args.workers, mass_step=args.mass_step, disc=disc, progress=update)
    for row in rows:
        times = row.pop("solve_times_s")
        row["median_solve_ms"] = 1e3 * float(np.median(times))
    _emit({"discretisation": disc.__dict__, "rows": rows}, args.json, lambda: _format_summary(rows))


def _format_summary(rows: Sequence[dict]) -> str:
    def cell(value) -> str:
        return "N/A" if value is None else f"{value:.3f}" if isinstance(value, float) else str(value)

    cols = ["torque_scale", "bos_scale", "transition_mass", "analytic_transition_mass", "critical_mass",
            "peak_velocity", "max_feasible_mass"]
    heads = ["torque", "BoS", "m_trans", "m_trans eq.10", "m_crit", "peak v (m/s)", "max m (kg)"]
    lines = ["  ".join(f"{h:>13}" for h in heads)]
    lines += ["  ".join(f"{cell(r.get(c)):>13}" for c in cols) for r in rows]
    return "\n".join(lines)


def _mass_flag(value: float) -> float:
    """--mass of the lift commands: an object mass the tasks have a pose for."""
    from .conditions import LiftingCondition

    return _condition(LiftingCondition, {"mass": value}, {"mass": "--mass"}).mass


def cmd_lift(args: argparse.Namespace) -> None:
    from . import engine
    from .conditions import LiftingCondition

    condition = _condition(LiftingCondition, {"task": args.task, "mass": args.mass, "constraint": args.constraint},
                           {"task": "task", "mass": "--mass", "constraint": "--constraint"})
    result = engine.solve(condition)

    def text() -> str:
        state = result.get("standing_state") or {}
        phases = ", ".join(f"{p['name']}: {p['status']}" for p in result.get("phases", []))
        rows = [f"  {o['guess']:<13} {o['intervals']:3d} intervals  cost {o['cost']:.4f}  "
                f"xdot(T1) {o['arrival_com_xdot']:+.4f} m/s  inside basin {o['inside_basin']}  "
                f"stabilisable {o['stabilisation_feasible']}{'  <- chosen' if o['chosen'] else ''}"
                for o in result.get("optima", []) if o["cost"] is not None]
        return "\n".join([f"lift {condition.task} ({condition.constraint}, {condition.mass} kg): "
                          f"feasible={result.get('feasible')} cost={result.get('cost')} "
                          f"standing inside BSB={state.get('inside_bsb')}  [{phases}]", *rows])

    _emit(result, args.json, text)


def cmd_check_basin(args: argparse.Namespace) -> None:
    from .problems.lifting_basin import check_basin

    try:
        report = check_basin(args.task, _mass_flag(args.mass))
    except ValueError as err:  # no basin (or no pose) at this mass
        raise BadInput(f"--mass: {err}") from None

    def text() -> str:
        rows = [f"  x {s['com_x']:+.4f} m  xdot {s['com_xdot']:+.4f} m/s  ({s['arrival']})  "
                f"inside {s['inside_basin']!s:<5}  stabilisable {s['stabilisation_feasible']}"
                for s in report["samples"]]
        return "\n".join([f"basin of the {args.task} at {report['mass']} kg: sufficient={report['sufficient']} "
                          f"tight={report['tight']} (margin {report['margin']} m/s)", *rows])

    _emit(report, args.json, text)


def cmd_simulate(args: argparse.Namespace) -> None:
    from .simulation import cases

    if args.model == "lift":
        return _simulate_lift(args)
    if args.task is not None:
        raise BadInput(f"task: only `simulate lift` takes one (got {args.task!r})")
    if args.velocity_scale is None:
        raise BadInput("--velocity-scale: required for a push of the reduced mechanism or the OP3")
    condition = _point_condition(args)
    if not 0.0 <= args.velocity_scale <= 3.0:
        raise BadInput("--velocity-scale: must be in [0, 3] (times the BSB)")
    run = cases.simulate_reduced if args.model == "reduced" else cases.simulate_op3
    try:
        result = run(condition, args.velocity_scale, args.variant)
    except ValueError as err:  # no BSB to push against
        raise BadInput(f"condition: {err}") from None

    def text() -> str:
        return (f"{result['outcome']}: push {result['initial_velocity']:+.4f} m/s = {args.velocity_scale:g} x BSB "
                f"{result['bsb_velocity']:+.4f} m/s ({result['variant']}, tracking {result['reference']}); "
                f"foot tilt max {result['foot_tilt_max']:.4f} rad, settle time {result['settle_time']}")

    _emit(result, args.json, text)


def _simulate_lift(args: argparse.Namespace) -> None:
    """`simulate lift hold|release`: the stored lifting trajectory (solved here if the store lacks it)
    tracked in MuJoCo, its outcome stored with `--db`."""
    from . import engine
    from .conditions import LiftingCondition
    from .simulation import cases

    if args.task is None:
        raise BadInput("task: `simulate lift` needs hold or release")
    mass = 0.6 if args.mass is None else args.mass
    condition = _condition(LiftingCondition, {"task": args.task, "mass": mass, "constraint": args.constraint},
                           {"task": "task", "mass": "--mass", "constraint": "--constraint"})
    store = _read_store(args.db)
    result = store.get_result(condition)
    if result is None:
        result = engine.solve(condition, inputs=resolve(registry.get("lifting").inputs)(store, condition))
    try:
        sim = cases.simulate_lift(condition, result, args.variant)
    except ValueError as err:  # an infeasible task has nothing to track
        raise BadInput(f"task: {err}") from None
    if args.store:
        from .simulation import validate
        from .store import Store

        Store(args.store).put_simulations([validate.lift_row(sim)])

    def text() -> str:
        return (f"lift {condition.task} ({condition.constraint}, {condition.mass} kg, {sim['variant']}): "
                f"{sim['outcome']}; CoM X velocity at T1 {sim['initial_velocity']:+.4f} m/s against the BSB's "
                f"{sim['bsb_velocity']}; foot tilt max {sim['foot_tilt_max']:.4f} rad, "
                f"settle time {sim['settle_time']}")

    _emit(sim, args.json, text)


def cmd_validate(args: argparse.Namespace) -> None:
    from .simulation import validate

    if not 0.0 < args.mass_step <= 2.0:
        raise BadInput("--mass-step: must be in (0, 2] kg")
    grid = {}
    for flag in ("hip_heights", "object_masses", "step_lengths"):
        try:
            grid[flag] = tuple(float(v) for v in getattr(args, flag).split(","))
        except ValueError:
            raise BadInput(f"--{flag.replace('_', '-')}: a comma-separated list of numbers") from None
    if args.model == "op3":
        conditions = validate.op3_conditions(grid["hip_heights"], grid["object_masses"], grid["step_lengths"])
        flags = {"mass": "--object-masses", "hip_height": "--hip-heights", "step_length": "--step-lengths"}
        for fields in conditions:  # here, not in a worker: a bad value is an exit 2 naming its flag
            _condition(Op3Condition, fields, flags)
    bar, update = _progress_bar(f"validate {args.model}")
    with bar:
        if args.model == "reduced":
            sweep = validate.validate_reduced(args.variant, args.mass_step, args.workers, update)
        else:
            sweep = validate.validate_op3(args.variant, conditions, args.workers, update)
    document = {"model": args.model, "variant": args.variant, **sweep}
    if args.db:
        from .store import Store

        document["stored"] = Store(args.db).put_simulations(sweep["rows"])

    def text() -> str:
        c = sweep["confusion"]
        return (f"{args.model} {args.variant}: {c['pushes']} pushes, BSB and simulation agree on "
                f"{100 * (c['agreement'] or 0):.1f} %  inside {c['inside']}  outside {c['outside']}")

    _emit(document, args.json, text)


def cmd_model(args: argparse.Namespace) -> None:
    from .models.op3 import planar_urdf

    sys.stdout.write(planar_urdf(args.description, args.limits) + "\n")


def cmd_serve(args: argparse.Namespace) -> None:
    from .server import serve

    serve(host=args.host, port=args.port, viewer_port=args.viewer_port, db=args.db, workers=args.workers,
          dask_scheduler=args.dask_scheduler, token=args.token, token_file=args.token_file,
          forwarded_allow_ips=args.forwarded_allow_ips, extra_hosts=args.allowed_hosts)


def cmd_precompute(args: argparse.Namespace) -> None:
    from .precompute import precompute

    try:
        manifest = precompute(db=args.db, suite=args.suite, workers=args.workers,
                              dask_scheduler=args.dask_scheduler, describe=args.describe)
    except ValueError as err:
        raise BadInput(f"--suite: {err}") from None
    _emit(manifest, True)


def _read_store(db: str | None):
    from . import paths
    from .store import Store

    return Store(paths.readable_db(db), readonly=True)


def cmd_summary(args: argparse.Namespace) -> None:
    rows = _read_store(args.db).summary()
    _emit({"rows": rows}, args.json, lambda: _format_summary(rows))


def cmd_export(args: argparse.Namespace) -> None:
    from .store import rows_to_csv

    rows = _read_store(args.db).export_rows(args.model, {})
    if args.format == "csv" and not args.json:
        sys.stdout.write(rows_to_csv(rows, args.model))
    else:
        _emit({"model": args.model, "rows": rows}, True)


# --- parser ----------------------------------------------------------------------------------------
class _Parser(argparse.ArgumentParser):
    """Reports a usage error as one line naming the argument (scripts read the last line)."""

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="bsb-explorer", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def command(name: str, handler, help_text: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(handler=handler)
        p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
        return p

    def condition_args(p: argparse.ArgumentParser, with_mass: bool, extra_models: tuple[str, ...] = ()) -> None:
        p.add_argument("model", choices=[*(f.name for f in registry.families() if f.cli_solve), *extra_models])
        p.add_argument("--torque-scale", type=float, help="reduced: torque limit / 3.56 N m")
        p.add_argument("--bos-scale", type=float, help="reduced: BoS / 0.127 m")
        if with_mass:
            p.add_argument("--mass", type=float, help="object mass, kg")
        p.add_argument("--hip-height", type=float, help="op3: hip pitch height, m")
        p.add_argument("--step-length", type=float, help="op3: step length, m")
        p.add_argument("--com-x", type=float, help="op3: initial CoM X, m")
        p.add_argument("--description", choices=["paper", "urdf"],
                       help="op3: the description, by its link masses (the paper's or the ROBOTIS URDF's)")
        p.add_argument("--urdf", metavar="PATH", help="op3: another planar description (joints and frames as "
                       "`model urdf op3` prints them) instead of --description")
        p.add_argument("--direction", choices=["forward", "backward"])
        p.add_argument("--limits", choices=list(LIMITS), help="op3: joint ranges (default: ROBOTIS's, widened "
                       "where the paper's poses need; wide: the project's earlier ranges)")

    p = command("solve", cmd_solve, "Solve one BSB point.")
    condition_args(p, with_mass=True)
    p = command("sweep", cmd_sweep, "Sweep the BSB over object mass (reduced), or over hip height and "
                "mass (op3, Fig. 6-8; --basin: over CoM X at hip 0.19 m, Fig. 9).")
    condition_args(p, with_mass=False)
    p.add_argument("--mass", type=float, help="op3 --basin: object mass, kg")
    p.add_argument("--basin", action="store_true", help="op3: the basin in CoM X - X velocity")
    p.add_argument("--mass-step", type=float, default=0.05)
    p.add_argument("--db", help="op3: resumable SQLite file")
    p.add_argument("--workers", type=int, default=1)
    p = command("simulate", cmd_simulate, "Simulate a push of k times the BSB in MuJoCo and classify the outcome "
                "(lift: track a lifting trajectory, paper Fig. 12).")
    condition_args(p, with_mass=True, extra_models=("lift",))
    p.add_argument("task", nargs="?", choices=["hold", "release"], help="lift: the task")
    p.add_argument("--velocity-scale", type=float, help="k: the push as a multiple of the BSB (reduced, op3)")
    p.add_argument("--constraint", choices=["bsb", "cop-margin"], default="bsb", help="lift: the threshold at T1")
    p.add_argument("--variant", choices=["ideal", "servo"], default="ideal",
                   help="ideal: the NLP's dynamics; servo: with the servos' armature, damping, friction")
    p.add_argument("--db", help="lift: the store the trajectory is read from (default: yours or the shipped one)")
    p.add_argument("--store", metavar="PATH", help="lift: store the outcome in this SQLite file (table `simulations`)")
    p = command("validate", cmd_validate, "Validation sweep: pushes of k x BSB in MuJoCo for k in 0.8-1.2, the "
                "largest balancing k per condition, and the BSB-vs-simulation confusion table.")
    p.add_argument("model", choices=["reduced", "op3"])
    p.add_argument("--variant", choices=["ideal", "servo"], default="ideal")
    p.add_argument("--mass-step", type=float, default=0.25, help="reduced: object mass step over each Table I row")
    p.add_argument("--hip-heights", default="0.12,0.155,0.19", help="op3: hip heights, m (comma-separated)")
    p.add_argument("--object-masses", default="0,0.6,1.2", help="op3: object masses, kg (comma-separated)")
    p.add_argument("--step-lengths", default="0,0.0635", help="op3: step lengths, m (comma-separated)")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--db", help="store the rows in this SQLite file (table `simulations`)")
    p = command("table1", cmd_table1, "The paper's Table I conditions, each with its summary.")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--mass-step", type=float, default=0.05)
    p.add_argument("--n-ctrl", type=int, default=10, help="B-spline control points per joint")
    p.add_argument("--samples", type=int, default=4, help="constraint samples per knot interval")
    p = command("lift", cmd_lift, "Lift-and-hold or lift-and-release trajectory optimisation (paper Sec. 6, 8), "
                "or `lift check-basin`: the threshold at T1 probed with the stabilisation it guards.")
    lift = p.add_subparsers(dest="task", required=True, parser_class=_Parser)
    for task in ("hold", "release"):
        q = lift.add_parser(task, help=f"lift-and-{task}: every local optimum found and the chosen one")
        q.add_argument("--json", action="store_true", help="print one JSON document on stdout")
        q.add_argument("--mass", type=float, default=0.6, help="object mass, kg")
        q.add_argument("--constraint", choices=["bsb", "cop-margin"], default="bsb", help="threshold at T1")
    q = lift.add_parser("check-basin", help="states inside and just outside the threshold at T1, each with "
                        "whether its stabilisation is feasible")
    q.set_defaults(handler=cmd_check_basin)
    q.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    q.add_argument("--task", choices=["hold", "release"], required=True)
    q.add_argument("--mass", type=float, default=0.6, help="object mass, kg")
    p = command("model", cmd_model, "Print a model description.")
    p.add_argument("format", choices=["urdf"])
    p.add_argument("name", choices=["op3"])
    p.add_argument("--description", choices=["paper", "urdf"], default="paper")
    p.add_argument("--limits", choices=list(LIMITS), default="default", help="joint ranges (models.op3.LIMITS)")
    p = command("serve", cmd_serve, "Serve the dashboard and REST API.")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8000)
    p.add_argument("--viewer-port", type=int, default=8080)
    p.add_argument("--db")
    p.add_argument("--workers", type=int)
    p.add_argument("--dask-scheduler")
    p.add_argument("--token", help="the token writes need (visible in the process list: prefer --token-file "
                                    "or $BSB_EXPLORER_TOKEN)")
    p.add_argument("--token-file", help="a file whose first line is the token writes need")
    p.add_argument("--forwarded-allow-ips",
                   help="proxies whose X-Forwarded-For is believed (comma-separated addresses or networks); "
                        "none by default")
    p.add_argument("--allowed-hosts", nargs="*", default=[],
                   help="Host names the server answers to beside loopback names and the --host name")
    p = command("precompute", cmd_precompute, "Build the precomputed database.")
    p.add_argument("--db")
    from .precompute import suite_names

    p.add_argument("--suite", choices=suite_names(), default="reduced",
                   help="a family's BSBs, all of them, or the MuJoCo validation sweeps (simulation[-family])")
    p.add_argument("--workers", type=int)
    p.add_argument("--dask-scheduler")
    p.add_argument("--describe", action="store_true",
                   help="solve nothing: write the manifest of what is stored, listing what is not under failed")
    p = command("summary", cmd_summary, "Critical and transition masses of every stored condition.")
    p.add_argument("--db")
    p = command("export", cmd_export, "Export stored results.")
    p.add_argument("--db")
    p.add_argument("--format", choices=["csv", "json"], default="csv")
    p.add_argument("--model", choices=list(registry.names()), default="reduced")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        args.handler(args)
    except BadInput as err:
        print(f"bsb-explorer {args.command}: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return 0


if __name__ == "__main__":
    sys.exit(main())
