"""A long fuzz campaign through the command line (``make fuzz``).

    python tests/cli/fuzz_campaign.py [--cases 5000] [--seed 0] [--kinds model,gust]
                                      [--real-sweeps 3] [--show 5]

Draws ``--cases`` mutated inputs (``_fuzz_cases.py``; split over the kinds by
:data:`SHARE`), runs each through :func:`gustwing.cli.main` in-process, and
prints the totals: cases per kind, exit 0, exit 2, escapes (with the first few
reproducers: argument list and file contents), cases that warned, and the
slowest case. Sweep cases are checked with ``--limit 0`` (no cluster); the
first ``--real-sweeps`` of them that pass are then run for real on a local
cluster of one worker (a few seconds each, time limit 60 s). Exit status 1 if
anything escaped, 0 otherwise.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path

from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import seed as hypothesis_seed

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _fuzz_cases import KINDS, Case, Outcome, run_case, strategy  # noqa: E402

#: Share of the cases per kind: model files reach the most code.
SHARE = {"model": 0.35, "params": 0.10, "gust": 0.12, "signal": 0.13, "sweep": 0.10, "argv": 0.20}
REAL_SWEEP_LIMIT = 60.0  # s: a local cluster starts in about 4 s


def split(n: int, kinds: list[str]) -> dict[str, int]:
    """``n`` cases over ``kinds`` in proportion to :data:`SHARE` (the total is ``n``)."""
    total = sum(SHARE[k] for k in kinds)
    counts = {k: int(n * SHARE[k] / total) for k in kinds}
    for k in sorted(kinds, key=lambda k: -SHARE[k])[: n - sum(counts.values())]:
        counts[k] += 1
    return counts


def draw_and_run(kind: str, n: int, seed: int, record, progress) -> None:
    """Run ``n`` cases of ``kind`` drawn by Hypothesis from ``seed``, handing each to ``record``."""
    if n <= 0:
        return

    @hypothesis_seed(seed)
    @settings(
        max_examples=n,
        derandomize=False,
        database=None,
        deadline=None,
        phases=[Phase.generate],  # nothing fails, so nothing to shrink
        suppress_health_check=list(HealthCheck),
    )
    @given(strategy(kind))
    def one(case: Case) -> None:
        record(run_case(case))
        progress()

    one()


def _signature(out: Outcome) -> str:
    """The escape's kind: its last traceback line (the exception), or its verdict."""
    lines = [ln for ln in (out.escape or "").splitlines() if ln.strip()]
    return lines[-1][:200] if lines else ""


def real_sweeps(outcomes: list[Outcome], k: int) -> list[Outcome]:
    """Run the first ``k`` sweep cases that passed their check, for real (one worker)."""
    done = []
    for o in outcomes:
        if len(done) >= k:
            break
        argv = list(o.case.argv)
        if o.case.kind != "sweep" or o.rc != 0 or "--scheduler" in argv:
            continue
        argv = argv[: -len(("--limit", "0"))]  # the check's --limit 0 comes last
        if "--workers" not in argv:
            argv += ["--workers", "1"]
        case = Case("sweep-run", tuple(argv), o.case.files, REAL_SWEEP_LIMIT)
        done.append(run_case(case))
    return done


def report(outcomes: list[Outcome], elapsed: float, show: int) -> int:
    by_kind: dict[str, list[Outcome]] = defaultdict(list)
    for o in outcomes:
        by_kind[o.case.kind].append(o)
    print(f"\nfuzz campaign: {len(outcomes)} cases in {elapsed:.0f} s")
    print(f"{'kind':<10} {'cases':>6} {'exit 0':>7} {'exit 2':>7} {'escapes':>8} {'warned':>7}")
    for kind in [*KINDS, "sweep-run"]:
        os_ = by_kind.get(kind, [])
        if not os_:
            continue
        print(
            f"{kind:<10} {len(os_):>6} {sum(o.rc == 0 and not o.escape for o in os_):>7} "
            f"{sum(o.rc == 2 and not o.escape for o in os_):>7} "
            f"{sum(bool(o.escape) for o in os_):>8} {sum(bool(o.warnings) for o in os_):>7}"
        )
    ok0 = sum(o.rc == 0 and not o.escape for o in outcomes)
    ok2 = sum(o.rc == 2 and not o.escape for o in outcomes)
    escapes = [o for o in outcomes if o.escape]
    print(f"{'total':<10} {len(outcomes):>6} {ok0:>7} {ok2:>7} {len(escapes):>8}")
    slow = max(outcomes, key=lambda o: o.elapsed)
    print(f"\nslowest case: {slow.elapsed:.2f} s, exit {slow.rc}\n{slow.case.reproducer(400)}")
    warned = Counter(w for o in outcomes for w in o.warnings)
    first = {}
    for o in outcomes:
        for w in o.warnings:
            first.setdefault(w, o)
    if warned:
        print(
            f"\nwarnings ({sum(warned.values())} in {sum(bool(o.warnings) for o in outcomes)} "
            "cases), the most frequent with their first case:"
        )
        for w, n in warned.most_common(show):
            print(f"  {n:>5}  {w[:300]}\n{first[w].case.reproducer(600)}\n")
    if not escapes:
        print("\nno escapes")
        return 0
    groups: dict[str, list[Outcome]] = defaultdict(list)
    for o in escapes:
        groups[_signature(o)].append(o)
    print(f"\n{len(escapes)} escapes of {len(groups)} kinds:")
    for sig, os_ in sorted(groups.items(), key=lambda kv: -len(kv[1])):
        print(f"\n== {len(os_)} x {sig}")
        for o in os_[:show]:
            print(o.case.reproducer(1500))
            tail = o.escape if "Traceback" in (o.escape or "") else f"{o.escape}\n{o.stderr}"
            print("--- what happened ---\n" + "\n".join(tail.strip().splitlines()[-8:]) + "\n")
    return 1


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description="fuzz gustwing's command line")
    p.add_argument("--cases", type=int, default=5000, help="cases in all (default 5000)")
    p.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    p.add_argument("--kinds", default=",".join(KINDS), help="kinds to draw: " + ",".join(KINDS))
    p.add_argument(
        "--real-sweeps", type=int, default=3, help="valid sweep specs to run for real (default 3)"
    )
    p.add_argument("--show", type=int, default=3, help="reproducers shown per escape kind")
    p.add_argument(
        "--save", metavar="DIR", help="write each escape's files and argv.txt to DIR/escape-N"
    )
    args = p.parse_args(argv)
    kinds = [k.strip() for k in args.kinds.split(",") if k.strip()]
    bad = [k for k in kinds if k not in KINDS]
    if bad:
        p.error(f"unknown kind {bad[0]!r}; expected some of {','.join(KINDS)}")
    counts = split(args.cases, kinds)
    outcomes: list[Outcome] = []
    t0 = time.monotonic()

    def progress() -> None:
        if len(outcomes) % 250 == 0:
            esc = sum(bool(o.escape) for o in outcomes)
            print(
                f"  {len(outcomes)}/{args.cases} cases, {esc} escapes, "
                f"{time.monotonic() - t0:.0f} s",
                file=sys.stderr,
                flush=True,
            )

    for i, kind in enumerate(kinds):
        draw_and_run(kind, counts[kind], args.seed * 1000 + i, outcomes.append, progress)
    if "sweep" in kinds and args.real_sweeps > 0:
        outcomes += real_sweeps(outcomes, args.real_sweeps)
    if args.save:
        for i, o in enumerate(o for o in outcomes if o.escape):
            o.case.save(Path(args.save) / f"escape-{i}")
    return report(outcomes, time.monotonic() - t0, args.show)


if __name__ == "__main__":  # the guard lets a sweep's local cluster spawn its workers
    sys.exit(main())
