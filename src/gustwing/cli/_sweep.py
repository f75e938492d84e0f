"""``gustwing sweep SPEC.toml --out DIR``: the command line of :mod:`gustwing.sweep`."""

from __future__ import annotations

import argparse

__all__ = ["add_sweep_parser", "cmd_sweep"]

HELP = "parameter sweeps and Monte Carlo runs on a Dask cluster (local or remote)"


def add_sweep_parser(subparsers, common: argparse.ArgumentParser | None = None):
    """Add the ``sweep`` command to ``subparsers`` (with the options of ``common``).

    ``common`` is the parent parser of the model options (``--set``, ``--params``,
    ``--feathers``, ``--modes``, ``--modal``, ``--aero``, ``--stall``); they apply
    on top of the specification (``--set`` of a swept parameter is an error).
    """
    s = subparsers.add_parser(
        "sweep",
        parents=[common] if common is not None else [],
        help=HELP,
        description=HELP + "; see docs/sweeps.md",
    )
    s.add_argument("spec", metavar="SPEC.toml", help="the sweep specification")
    s.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="sweep folder: new, or one this spec ran in (its done cases are skipped)",
    )
    s.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="a running Dask scheduler, e.g. tcp://127.0.0.1:8786 "
        "(default: an embedded local cluster)",
    )
    s.add_argument(
        "--workers", type=int, metavar="N", help="worker processes of the local cluster (default 2)"
    )
    s.add_argument(
        "--limit", type=int, metavar="N", help="compute at most N cases now (the rest later)"
    )
    s.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    s.set_defaults(fn=cmd_sweep)
    return s


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run ``gustwing sweep``; returns the exit code (errors are raised)."""
    from ..sweep._run import run_sweep
    from ..sweep._spec import load_spec
    from ._args import _floats

    options = {
        "n_feathers": getattr(args, "feathers", None),
        "n_modes": getattr(args, "modes", None),
        "modal": getattr(args, "modal", None),
        "aero": getattr(args, "aero", None),
        "stall": getattr(args, "stall", None) or None,  # store_true: False means not given
    }
    spec = load_spec(
        args.spec,
        parameter_files=getattr(args, "params", None) or [],
        set_values=_floats(getattr(args, "set", None), "--set"),
        options=options,
    )
    res = run_sweep(
        spec,
        args.out,
        scheduler=args.scheduler,
        n_workers=args.workers,
        progress=not args.quiet,
        limit=args.limit,
    )
    n = res.summary["count"]
    state = "" if res.complete else f"; {res.total - n} to do: run again to go on"
    print(
        f"wrote {res.results}: {n} of {res.total} cases ({res.computed} computed, "
        f"{res.skipped} done before) in {res.elapsed:.1f} s; summary in {res.summary_path}{state}"
    )
    return 0
