"""``gustwing design``: a controller for a model's GMS, written to DIR; and the loop
that ``gustwing simulate --controller`` closes with it."""

from __future__ import annotations

import json
import math
from pathlib import Path

from ..errors import InputError

__all__ = ["add_design_parser", "cmd_design", "close_loop"]

KINDS = ("local", "lqg", "h2", "hinf")


def add_design_parser(sub, common) -> None:
    """The ``design`` subcommand."""
    s = sub.add_parser(
        "design", parents=[common], help="a controller (local, LQG, H2, H-infinity) and its loop"
    )
    s.add_argument("model", help="a model file or a built-in (linearised at its trim: uav)")
    s.add_argument("--controller", required=True, choices=KINDS)
    for opt, what in (
        ("--disturbance", "input the disturbance enters by (repeatable)"),
        ("--control", "input the controller drives (repeatable; with * a group: one signal)"),
        ("--measure", "output the controller reads (repeatable; with * the group's mean)"),
        ("--output", "performance output (repeatable)"),
    ):
        s.add_argument(opt, action="append", required=True, metavar="NAME", help=what)
    s.add_argument(
        "--weight",
        action="append",
        type=float,
        metavar="W",
        help="weight of each --output, in their order (default 1 each)",
    )
    s.add_argument("--effort", type=float, default=1.0, help="weight of every control (> 0)")
    s.add_argument("--noise", type=float, default=1e-3, help="measurement noise (> 0)")
    s.add_argument(
        "--turbulence",
        metavar="SPEC",
        help="the disturbance's forming filter, e.g. dryden:component=w,h=50,"
        "severity=moderate,V=8 (default: white noise)",
    )
    s.add_argument(
        "--order", type=int, metavar="N", help="lqg, h2, hinf: design on a balanced truncation"
    )
    s.add_argument(
        "--gain", type=float, metavar="K", help="local: this gain (e.g. the paper's K_ctl), untuned"
    )
    s.add_argument(
        "--tau", type=float, metavar="S", help="local: a first-order filter k/(tau s + 1) [s]"
    )
    s.add_argument(
        "--at",
        action="append",
        metavar="NAME=VALUE",
        help="operating point for a nonlinear model (default: the uav's trim)",
    )
    s.add_argument("--out", required=True, metavar="DIR", help="folder for design.json")
    s.set_defaults(fn=cmd_design)


def _linearised(args, model):
    """``(ss, outputs, inputs)``: the state space, and the model's outputs and inputs
    (by name) where it was linearised (empty: a linear model, its operating point
    zero)."""
    from ..control._loop import outputs_at
    from ._main import _linear_point

    ss, x0, u0 = _linear_point(args, model)
    return ss, ({} if x0 is None else outputs_at(model, x0, u0)), u0


def cmd_design(args) -> int:
    from .._io import atomic_write_text
    from ..control import design_record, h2, hinf, local, lqg, plant, turbulence_filter
    from ._main import _floats, _load

    for opt in ("effort", "noise"):
        v = getattr(args, opt)
        if not (math.isfinite(v) and v > 0):
            raise InputError(f"--{opt}: expected a positive number, found {v:g}")
    if args.order is not None and args.controller == "local":
        raise InputError("--order applies to --controller lqg, h2 or hinf")
    for opt in ("gain", "tau"):
        if getattr(args, opt) is not None and args.controller != "local":
            raise InputError(f"--{opt} applies to --controller local")
    if args.weight is not None and len(args.weight) != len(args.output):
        raise InputError(
            f"--weight: expected one per --output ({len(args.output)}), found {len(args.weight)}"
        )
    forming = turbulence_filter(args.turbulence) if args.turbulence else None
    model = _load(args)
    ss, outs, ins = _linearised(args, model)
    p = plant(
        ss,
        disturbances=args.disturbance,
        controls=args.control,
        measurements=args.measure,
        performance=args.output,
        weights=args.weight,
        effort=args.effort,
        noise=args.noise,
        forming=forming,
    )
    if args.controller == "local":
        d = local(p, gain=args.gain, tau=args.tau)
    else:
        fn = {"lqg": lqg, "h2": h2, "hinf": hinf}[args.controller]
        d = fn(p, order=args.order)
    rec = design_record(p, d, outputs=outs, inputs=ins)
    rec["parameters"] = _floats(args.set, "--set")
    rec["model_parameters"] = {n: float(v.value) for n, v in model.parameters.items()}
    rec["turbulence"] = args.turbulence
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    from ..control._compare import comparison_rows, design_figure

    rows = comparison_rows(p, d)
    files = [out / "design.json", out / "controller.json", out / "comparison.csv"]
    atomic_write_text(files[0], json.dumps(rec) + "\n")
    atomic_write_text(files[1], d.controller.to_json() + "\n")
    atomic_write_text(files[2], "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    fig = design_figure(p, d)
    files.append(out / "design.png")
    fig.savefig(files[-1], dpi=110)
    extra = ""
    if d.gamma is not None:  # H-infinity: the gamma its closed loop achieves, checked
        extra = f", gamma {d.gamma:.6g} (optimum {d.gamma_opt:.6g}"
        if d.order is not None:  # the bound is the truncation's closed loop's
            extra += f"; {d.hinf_synthesis:.6g} on the truncation"
        extra += ")"
    extra += f", gain {d.gain:.6g}" if d.gain is not None else ""
    worst = min((m.disk_margin for m in d.margins), default=math.inf)
    print(
        f"{d.kind}: {len(d.controller.states)} controller states; closed loop H2 norm "
        f"{d.h2_norm:.6g} (from the disturbances alone {d.h2_disturbance:.6g}), H-infinity "
        f"norm {d.hinf_norm:.6g}{extra}; smallest disk margin {worst:.3g}"
    )
    for r in rows[1:]:
        change = f" ({r[3]:+.1f} %)" if math.isfinite(r[3]) else ""
        print(f"  {r[0]}: RMS {r[1]:.4g} open loop, {r[2]:.4g} closed{change}")
    print("wrote " + ", ".join(str(f) for f in files))
    return 0


def close_loop(args, model, inputs: dict, given: set[str]):
    """``(system, inputs, report)``: ``model`` with the controller of ``--controller``
    closed around it (limited unless ``--no-limits``), the inputs less the ones it
    drives, and a function of the result giving the lines that say what the
    actuators did."""
    from ..control import actuator_limits, controlled, load_design, saturation_statistics
    from ..control._loop import check_parameters, differing_parameters
    from ._main import _start_params

    rec = load_design(args.controller)
    check_parameters(rec, model, f"--controller {args.controller}")
    differ = differing_parameters(rec, model)
    limits = None if args.no_limits else actuator_limits(_start_params(args))
    system = controlled(model, rec, limits=limits)
    driven = [n for n in model.inputs if n not in system.inputs]
    clash = sorted(set(driven) & given)
    if clash:
        raise InputError(
            f"--input {clash[0]}: driven by the controller of {args.controller}; leave it out"
        )
    kept = {k: v for k, v in inputs.items() if k not in driven}

    def report(res) -> list[str]:
        lines = []
        if differ:
            lines.append(
                f"note: {len(differ)} parameter(s) differ from the model the controller was "
                f"designed on ({', '.join(differ[:4])}{' ...' if len(differ) > 4 else ''})"
            )
        if limits is None:
            return [*lines, f"controller {rec['kind']}: actuators unlimited (--no-limits)"]
        st = saturation_statistics(res, system, limits)
        order = sorted(range(len(st.channels)), key=lambda j: -st.fraction[j])
        lines.append(f"controller {rec['kind']}: current limit {limits.current:g} A")
        for j in order[:4]:
            lines.append(
                f"  {st.channels[j]}: at the limit {100 * st.fraction[j]:.1f} % of the run "
                f"({st.spells[j]} spells, longest {st.longest[j]:.3g} s), applied RMS "
                f"{st.rms_applied[j]:.3g}"
            )
        if len(order) > 4:
            lines.append(f"  ... {len(order) - 4} more channels, at the limit less often")
        if math.isfinite(st.travel_fraction):
            lines.append(f"  a flap beyond its travel {100 * st.travel_fraction:.1f} % of the run")
        return lines

    return system, kept, report
