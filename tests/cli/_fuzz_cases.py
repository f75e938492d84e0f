"""Mutated command-line inputs for the fuzz test (``test_fuzz.py``) and the campaign.

A :class:`Case` is an argument list for :func:`gustwing.cli.main` and the files it
reads (model files, parameter files, gust records, sweep specifications),
written into a fresh temporary folder that is the working directory while it
runs. The strategies start from valid inputs (the example models, built-in
models exported as model files, valid specs and argument lists) and mutate
them: lines deleted, duplicated, truncated and corrupted; bonds swapped or left
dangling; kinds, keys and values replaced with wrong types, huge, tiny,
non-finite, non-ASCII and over-long values; expressions with unknown names or
syntax errors. :func:`run_case` runs one case in-process and says whether it
ended as the command line promises: exit 0, or exit 2 with exactly one stderr
line starting with ``error:``, within :data:`CASE_TIME_LIMIT`; and a success
must not have written NaN or inf (into a CSV it made, or a ``--json`` answer).
Warnings are recorded with the outcome, not counted as escapes.

Every output path is relative (inside the case's folder): a mutated argument
list never writes anywhere else.
"""

from __future__ import annotations

import contextlib
import difflib
import functools
import io
import json
import math
import os
import re
import shlex
import signal
import tempfile
import threading
import time
import traceback
import warnings
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hypothesis import assume
from hypothesis import strategies as st

import gustwing

__all__ = [
    "CASE_TIME_LIMIT",
    "KINDS",
    "Case",
    "Outcome",
    "judge",
    "run_case",
    "strategy",
]

#: Seconds one case may take (the slowest valid ones take well under 1 s).
CASE_TIME_LIMIT = 10.0
#: The memory budget the cases run under (``GUSTWING_MAX_MEMORY``): small, so a
#: mutated time grid is refused before it fills a shared machine's memory.
MEMORY_BUDGET = "512M"

EXAMPLES = Path(gustwing.__file__).resolve().parent / "examples"
KINDS = ("model", "params", "gust", "signal", "sweep", "argv")


# -- cases and outcomes ----------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One run of ``gustwing``: ``argv`` with ``files`` (name -> text or bytes) beside it."""

    kind: str
    argv: tuple[str, ...]
    files: tuple[tuple[str, str | bytes], ...] = ()
    time_limit: float = CASE_TIME_LIMIT
    base: tuple[tuple[str, str], ...] = ()  # file name -> the valid text it was mutated from

    def reproducer(self, max_chars: int = 3000) -> str:
        """The command and the files (a diff where a file is a mutated valid one)."""
        lines = [f"[{self.kind}] gustwing {shlex.join(self.argv)}"]
        bases = dict(self.base)
        used = [(n, t) for n, t in self.files if any(n in a for a in self.argv)]
        others = [n for n, _ in self.files if not any(n in a for a in self.argv)]
        if others:  # files that only support the case (the cell.toml of chain3)
            lines.append(f"(also: {', '.join(others)})")
        for name, text in used:
            body = text if isinstance(text, str) else repr(text)
            if name in bases and isinstance(text, str):
                old, new = bases[name], text
                if _parse(old) is not None and _parse(new) is not None:  # compare data, not layout
                    old, new = to_toml(_parse(old)), to_toml(_parse(new))
                diff = difflib.unified_diff(
                    old.splitlines(), new.splitlines(), "valid", name, n=0, lineterm=""
                )
                body = "\n".join(line[:300] for line in diff)
                name = f"{name}, as a diff from the valid file"
            if len(body) > max_chars:
                body = body[:max_chars] + f"... ({len(body)} characters)"
            lines += [f"--- {name} ---", body.rstrip("\n")]
        return "\n".join(lines)

    def save(self, folder: Path) -> None:
        """Write the files and ``argv.txt`` (the command) into ``folder``, to rerun by hand."""
        folder.mkdir(parents=True, exist_ok=True)
        for name, body in self.files:
            if isinstance(body, bytes):
                (folder / name).write_bytes(body)
            else:
                (folder / name).write_text(body, encoding="utf-8")
        (folder / "argv.txt").write_text(f"gustwing {shlex.join(self.argv)}\n", encoding="utf-8")


@dataclass(frozen=True)
class Outcome:
    """How a case ended. ``escape`` says why it broke the promise (None: it kept it)."""

    case: Case
    rc: int | None
    stdout: str
    stderr: str
    elapsed: float
    escape: str | None
    warnings: tuple[str, ...] = ()


class CaseTimeout(BaseException):
    """Raised by the alarm in a case that runs past its time limit."""


@contextlib.contextmanager
def _time_limit(seconds: float) -> Iterator[None]:
    """Interrupt the block after ``seconds`` (main thread, POSIX; elsewhere: measure only)."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(
        signal, "setitimer"
    ):
        yield
        return

    def on_alarm(signum, frame):
        raise CaseTimeout

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@contextlib.contextmanager
def _environment(**values: str) -> Iterator[None]:
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def judge(rc: int | None, stderr: str) -> str | None:
    """Why an exit code and stderr break the promise of the command line (None: they keep it)."""
    if "Traceback (most recent call last)" in stderr:
        return "a traceback on stderr"
    if rc == 0:
        return None
    if rc == 2:
        lines = stderr.splitlines()
        if len(lines) == 1 and lines[0].startswith("error: "):
            return None
        return f"exit 2 with {len(lines)} stderr lines (expected one 'error:' line)"
    return f"exit code {rc}"


_NON_FINITE = re.compile(r"(?<![\w.])[-+]?(?:nan|inf|infinity)(?![\w.])", re.IGNORECASE)


def _non_finite(folder: Path, inputs: set[str], argv: tuple[str, ...], stdout: str) -> str | None:
    """A success that wrote NaN or inf (a CSV it made, a JSON answer) is an escape too."""
    for path in sorted(folder.rglob("*.csv")):
        if path.name in inputs:
            continue
        text = path.read_text(encoding="utf-8", errors="replace")
        if _NON_FINITE.search(text):
            return f"exit 0, but {path.name} holds NaN or inf"
    if "--json" in argv and _NON_FINITE.search(stdout):
        return "exit 0, but the JSON on stdout holds NaN or inf"
    return None


def run_case(case: Case, time_limit: float | None = None) -> Outcome:
    """Run ``case`` through :func:`gustwing.cli.main` in a temporary folder; never raises."""
    from gustwing.cli import main

    limit = case.time_limit if time_limit is None else time_limit
    out, err = io.StringIO(), io.StringIO()
    rc: int | None = None
    escape: str | None = None
    caught: list[warnings.WarningMessage] = []
    cwd = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="gustwing-fuzz-") as tmp:
        for name, body in case.files:
            path = Path(tmp) / name
            if isinstance(body, bytes):
                path.write_bytes(body)
            else:
                path.write_text(body, encoding="utf-8")
        t0 = time.perf_counter()
        try:
            os.chdir(tmp)
            with (
                _environment(GUSTWING_MAX_MEMORY=MEMORY_BUDGET, MPLBACKEND="Agg"),
                contextlib.redirect_stdout(out),
                contextlib.redirect_stderr(err),
                warnings.catch_warnings(record=True) as caught,
                _time_limit(limit),
            ):
                warnings.simplefilter("always")
                rc = main(list(case.argv))
        except CaseTimeout:
            escape = f"ran past the time limit of {limit:g} s"
        except SystemExit as exc:  # --help, --version: argparse exits by itself
            rc = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        except BaseException as exc:  # anything that leaves main() is what we look for
            if isinstance(exc, KeyboardInterrupt):
                raise
            escape = "".join(traceback.format_exception(exc)).rstrip()
        finally:
            elapsed = time.perf_counter() - t0
            os.chdir(cwd)
        stderr = err.getvalue()
        if escape is None:
            escape = judge(rc, stderr)
        if escape is None and rc == 0:
            escape = _non_finite(Path(tmp), {n for n, _ in case.files}, case.argv, out.getvalue())
    if escape is None and elapsed > limit:
        escape = f"took {elapsed:.1f} s, over the time limit of {limit:g} s"
    seen = tuple(
        dict.fromkeys(
            f"{w.category.__name__}: {w.message} ({Path(w.filename).name}:{w.lineno})"
            for w in caught
        )
    )
    # the tails only: a campaign keeps thousands of outcomes
    return Outcome(case, rc, out.getvalue()[-4000:], stderr[-4000:], elapsed, escape, seen)


# -- a small TOML writer (the standard library only reads TOML) -------------------------


@dataclass(frozen=True)
class Raw:
    """TOML text written as is (dates, times: types the models never expect)."""

    text: str


def _tkey(k: object) -> str:
    k = str(k)
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else _tstr(k)


def _tstr(s: str) -> str:
    # JSON string escapes are TOML's; DEL must be escaped in TOML, not in JSON
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")


def _tvalue(v: object) -> str:
    if isinstance(v, Raw):
        return v.text
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _tstr(v)
    if isinstance(v, Mapping):
        if not v:
            return "{}"
        return "{ " + ", ".join(f"{_tkey(k)} = {_tvalue(x)}" for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_tvalue(x) for x in v) + "]"
    if hasattr(v, "isoformat"):  # date, time, datetime read back by tomllib
        return v.isoformat()
    raise TypeError(f"cannot write {v!r} as TOML")


def to_toml(data: Mapping[str, Any]) -> str:
    """``data`` as TOML: scalars and arrays first, then one ``[table]`` per mapping."""
    head = [f"{_tkey(k)} = {_tvalue(v)}" for k, v in data.items() if not isinstance(v, Mapping)]
    body = []
    for k, v in data.items():
        if isinstance(v, Mapping):
            body.append(f"\n[{_tkey(k)}]")
            body.extend(f"{_tkey(kk)} = {_tvalue(vv)}" for kk, vv in v.items())
    return "\n".join(head + body) + "\n"


def _parse(text: str) -> dict | None:
    import tomllib

    try:
        return tomllib.loads(text)
    except (tomllib.TOMLDecodeError, RecursionError):
        return None


# -- the pools of wrong values ---------------------------------------------------------

HUGE, TINY = 1e308, 1e-320
NUMBERS: tuple[float | int, ...] = (
    HUGE,
    -HUGE,
    1.7976931348623157e308,
    1e300,
    1e200,
    1e154,  # squared: over the largest double
    1e-154,  # squared: under the smallest normal double
    1e-300,
    1e-308,
    TINY,
    5e-324,
    -5e-324,
    0.0,
    -0.0,
    math.inf,
    -math.inf,
    math.nan,
    -1.0,
    -1e-12,
    1e-12,
    0.5,
    1.0,
    2.0,
    1e6,
    0,
    1,
    -1,
    2,
    3,
    1000000,
    2**63 - 1,
    -(2**63),
    10**400,  # an integer no double holds
)
WORDS: tuple[str, ...] = (
    "",
    " ",
    "x",
    "é",
    "ünïcødé",
    "名前",
    "\u202e",
    "\u00a0",
    "\t",
    "a\nb",
    "\x00",
    "x" * 5000,
    "1e308",
    "nan",
    "inf",
    "-1",
    "0",
    "true",
    "K.q",
    "../x",
    "{seed}",
)
OTHER: tuple[object, ...] = (
    True,
    False,
    [],
    [1.0, 2.0],
    ["a", "b", "c"],
    [[1, 2], [3]],
    {},
    {"value": 1e308},
    {"value": "x"},
    {"a": {"b": 1}},
    Raw("1979-05-27T07:32:00Z"),
    Raw("07:32:00"),
)
ELEMENT_KINDS = ("Se", "Sf", "MSe", "MSf", "I", "C", "R", "TF", "MTF", "GY", "MGY", "0", "1")
ELEMENT_KINDS += ("De", "Df", "se", "i", "", "X", "00", "Se ")
NUMBER_TEXTS = tuple(
    "1e400" if isinstance(v, int) and abs(v) > 2**64 else repr(v) for v in NUMBERS
) + ("1e999", "-1e999", "0x10", "1_0", "1e", "--1", "+inf", "NaN", "", "1,5", "½", "٣")


def values() -> st.SearchStrategy[object]:
    """A wrong value of any type (numbers weigh most: they reach furthest)."""
    return st.one_of(
        st.sampled_from(NUMBERS),
        st.sampled_from(NUMBERS),
        st.sampled_from(WORDS),
        st.sampled_from(OTHER),
        st.floats(allow_nan=True, allow_infinity=True),
        st.text(st.characters(blacklist_categories=("Cs",)), max_size=12),
    )


@functools.cache
def expressions(names: tuple[str, ...]) -> st.SearchStrategy[str]:
    """Expressions of ``names`` (and unknown ones): valid, wrong and broken."""
    numbers = st.sampled_from(
        ("1e308", "1e-320", "5e-324", "0", "0.0", "1", "2", "1e154", "pi", "-1", "1e999")
    )
    atoms = st.one_of(
        st.sampled_from(names or ("x",)),
        numbers,
        st.sampled_from(("zz", "K.x", "q", "f", "p", "e", "pi.q", "t", "_x", "J.q.e")),
    )
    funcs = ("sin", "cos", "exp", "log", "sqrt", "abs", "tanh", "sinh", "cosh", "atan", "sign")
    funcs += ("foo", "__import__", "eval", "open")
    two = ("atan2", "min", "max")

    def grow(child):
        return st.one_of(
            st.tuples(child, st.sampled_from((" + ", " - ", " * ", " / ", "**")), child).map(
                "".join
            ),
            st.tuples(st.sampled_from(funcs), child).map(lambda t: f"{t[0]}({t[1]})"),
            st.tuples(st.sampled_from(two), child, child).map(lambda t: f"{t[0]}({t[1]}, {t[2]})"),
            child.map(lambda s: f"-({s})"),
        )

    good = st.recursive(atoms, grow, max_leaves=5)
    breakers = ("(", ")", "**", ",", "lambda: 0", "[1]", "'s'", " if 1 else ", ".", "=", "@")
    broken = st.tuples(good, st.sampled_from(breakers), st.integers(0, 30)).map(
        lambda t: t[0][: t[2]] + t[1] + t[0][t[2] :]
    )
    return st.one_of(good, good, broken)


# -- mutations of text and of parsed TOML ---------------------------------------------

CORRUPT = ('"', "'", "[", "]", "{", "}", "=", ",", ".", "#", "\\", "\n", "\t", " ", "é")
CORRUPT += ("\u00a0", "\x7f", "0", "9", "e", "-", "+", "nan", "inf", '""', "[[", "]]")
NUMBER_RE = re.compile(r"(?<![\w.])[-+]?(?:\d+\.?\d*(?:[eE][-+]?\d+)?|inf|nan)(?![\w.])")
STRING_RE = re.compile(r'"(?:[^"\\\n]|\\.)*"')


@st.composite
def text_mutation(draw, text: str) -> str:
    """One change to ``text`` as lines and characters."""
    lines = text.splitlines(keepends=True) or [""]
    i = draw(st.integers(0, len(lines) - 1))
    op = draw(
        st.sampled_from(
            ("delete", "duplicate", "swap", "truncate", "cut-line", "corrupt", "number", "string")
        )
    )
    if op == "delete":
        del lines[i]
    elif op == "duplicate":
        lines.insert(i, lines[i])
    elif op == "swap":
        j = draw(st.integers(0, len(lines) - 1))
        lines[i], lines[j] = lines[j], lines[i]
    elif op == "truncate":
        return text[: draw(st.integers(0, max(len(text) - 1, 0)))]
    elif op == "cut-line":
        lines[i] = lines[i][: draw(st.integers(0, len(lines[i])))]
    elif op == "corrupt":
        k = draw(st.integers(0, len(text)))
        n = draw(st.integers(0, 2))
        return text[:k] + draw(st.sampled_from(CORRUPT)) + text[k + n :]
    else:
        rx = NUMBER_RE if op == "number" else STRING_RE
        spans = [m.span() for m in rx.finditer(text)]
        if not spans:
            return text
        a, b = draw(st.sampled_from(spans))
        if op == "number":
            new = draw(st.sampled_from(NUMBER_TEXTS + ('"x"', "true", "[]")))
        else:
            new = _tvalue(draw(st.one_of(st.sampled_from(WORDS), st.sampled_from(NUMBERS))))
        return text[:a] + new + text[b:]
    return "".join(lines)


def _paths(node: object, path: tuple = ()) -> list[tuple]:
    """Every key/index path below ``node`` (not the root itself)."""
    out: list[tuple] = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append((*path, k))
            out += _paths(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append((*path, i))
            out += _paths(v, (*path, i))
    return out


def _at(data: object, path: tuple) -> object:
    for p in path:
        data = data[p]  # type: ignore[index]
    return data


@st.composite
def data_mutation(draw, data: dict, pools: Mapping[str, st.SearchStrategy]) -> dict:
    """One change to parsed TOML ``data`` (in place; returned for convenience).

    ``pools`` maps a key name (``kind``, ``value``, ``law``, ...) to the values
    worth putting there; any other key gets :func:`values`.
    """
    paths = _paths(data)
    if not paths:
        data[draw(st.sampled_from(("x", "name", "model")))] = draw(values())
        return data
    path = draw(st.sampled_from(paths))
    parent, key = _at(data, path[:-1]), path[-1]
    op = draw(st.sampled_from(("replace", "replace", "replace", "delete", "rename", "copy")))
    if op == "replace":
        name = key if isinstance(key, str) else (path[-2] if len(path) > 1 else "")
        pool = pools.get(str(name), pools.get("*", values()))
        parent[key] = draw(st.one_of(pool, values()) if draw(st.booleans()) else pool)
    elif op == "delete":
        del parent[key]
    elif op == "rename" and isinstance(parent, dict):
        new = draw(
            st.sampled_from(
                (key.upper(), key + "x", "", " ", "é", "a.b", "value", "kind", "ratio", "law")
            )
        )
        parent[new] = parent.pop(key)
    elif op == "copy" and isinstance(parent, dict):
        parent[f"{key}_copy"] = _copy(parent[key])
    elif isinstance(parent, list):
        parent.insert(key, _copy(parent[key]))
    return data


def _copy(v: object) -> object:
    return json.loads(json.dumps(v, default=str)) if isinstance(v, (dict, list)) else v


@st.composite
def mutated(
    draw,
    text: str,
    pools: Mapping[str, st.SearchStrategy],
    extra: Callable[[dict], st.SearchStrategy[dict]] | None = None,
    max_changes: int = 3,
) -> str:
    """``text`` (TOML) after 1 to ``max_changes`` text, data or ``extra`` mutations."""
    for _ in range(draw(st.integers(1, max_changes))):
        data = _parse(text)
        how = draw(st.sampled_from(("text", "data", "extra", "extra")))
        if data is None or how == "text":
            text = draw(text_mutation(text))
        elif how == "extra" and extra is not None:
            text = to_toml(draw(extra(data)))
        else:
            text = to_toml(draw(data_mutation(data, pools)))
    return text


# -- valid starting points: models ------------------------------------------------------


@dataclass(frozen=True)
class ModelInfo:
    """What a valid model file offers, to build commands that reach deep."""

    text: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    states: tuple[str, ...]
    params: tuple[str, ...]
    elements: tuple[str, ...]
    linear: bool

    @property
    def names(self) -> tuple[str, ...]:
        """Names an expression in this model may use."""
        return self.inputs + self.states + self.params + self.outputs


def _info(text: str, bg) -> ModelInfo:
    m = bg.build()
    return ModelInfo(
        text,
        tuple(m.inputs),
        tuple(m.output_names),
        tuple(m.states),
        tuple(bg.parameters),
        tuple(bg.elements),
        m.is_linear,
    )


@functools.cache
def models() -> dict[str, ModelInfo]:
    """The example models and (small) built-ins exported as model files, by file name."""
    from gustwing.bondgraph import read_model
    from gustwing.bondgraph import to_toml as export
    from gustwing.models import builtin

    out = {}
    for path in sorted(EXAMPLES.glob("*.toml")):
        out[path.name] = _info(path.read_text(encoding="utf-8"), read_model(path))
    for name, opts in (
        ("feather", {}),
        ("wing", {}),
        ("wing", {"aero": "unsteady", "stall": True}),
        ("gms", {"n_feathers": 2}),
        ("wing-gms", {"n_feathers": 2}),
    ):
        bg = builtin(name, **opts)
        tag = "-".join([name, *(str(v) for v in opts.values())])
        out[f"export-{tag}.toml"] = _info(export(bg), bg)
    return out


@functools.cache
def model_pools(info: ModelInfo) -> dict[str, st.SearchStrategy]:
    """Values worth trying at each key of a model file."""
    exprs = expressions(info.names)
    elems = st.sampled_from(info.elements + ("nope", "", "J.x", "é", "cell1.left"))
    return {
        "kind": st.sampled_from(ELEMENT_KINDS),
        "value": st.one_of(st.sampled_from(NUMBERS), exprs, st.sampled_from(info.params or ("m",))),
        "ratio": st.one_of(st.sampled_from(NUMBERS), exprs),
        "law": exprs,
        "expr": exprs,
        "input": st.sampled_from(info.inputs + ("", "u", "F", "K.q", "é")),
        "bonds": st.lists(st.lists(elems, max_size=3), max_size=4),
        "name": st.sampled_from(WORDS),
        "model": st.sampled_from(("cell.toml", "nope.toml", "m.toml", "", ".", "\x00", "cell")),
        "copies": st.sampled_from((0, -1, 1, 2, 3, 1.5, True, "2", 10**400)),
        "*": st.one_of(st.sampled_from(NUMBERS), exprs, st.sampled_from(info.elements)),
    }


@functools.cache
def model_mutation(info: ModelInfo) -> Callable[[dict], st.SearchStrategy[dict]]:
    """Change what the engine computes with: an element's field, a parameter, a bond."""
    pools = model_pools(info)
    numbers = st.sampled_from(NUMBERS)
    fields = {
        "value": st.one_of(numbers, numbers, pools["value"]),
        "ratio": st.one_of(numbers, numbers, pools["ratio"]),
        "law": pools["law"],
        "expr": pools["expr"],
        "kind": pools["kind"],
        "input": pools["input"],
        "description": st.sampled_from(WORDS),
    }

    @st.composite
    def change(draw, data: dict) -> dict:
        target = draw(st.sampled_from(("element", "element", "element", "parameter", "bond")))
        elements, params = data.get("elements"), data.get("parameters")
        if target == "parameter" and isinstance(params, dict) and params:
            name = draw(st.sampled_from(sorted(params)))
            v = draw(numbers)
            if isinstance(params[name], dict):
                params[name]["value"] = v
            else:
                params[name] = v
        elif target == "element" and isinstance(elements, dict) and elements:
            spec = elements[draw(st.sampled_from(sorted(elements)))]
            if not isinstance(spec, dict):
                return data
            have = sorted(k for k in spec if k in fields and k not in ("kind", "description"))
            if have and draw(st.integers(0, 3)):  # mostly what the element already has
                key = draw(st.sampled_from(have))
            else:
                key = draw(st.sampled_from(sorted(fields)))
            spec[key] = draw(fields[key])
        else:
            _bond_change(draw, data, pools)
        return data

    return change


def _bond_change(draw, data: dict, pools: Mapping[str, st.SearchStrategy]) -> None:
    """Swap, reverse, dangle, repeat or drop a bond of parsed model data."""
    bonds = data.get("bonds")
    if not isinstance(bonds, list) or not bonds:
        data["bonds"] = draw(pools["bonds"])
        return
    i = draw(st.integers(0, len(bonds) - 1))
    op = draw(st.sampled_from(("reverse", "swap", "dangle", "repeat", "drop", "self")))
    pair = bonds[i]
    if op == "reverse" and isinstance(pair, list):
        bonds[i] = pair[::-1]
    elif op == "swap":
        j = draw(st.integers(0, len(bonds) - 1))
        a, b = bonds[i], bonds[j]
        if isinstance(a, list) and isinstance(b, list) and a and b:
            a[-1], b[-1] = b[-1], a[-1]
    elif op == "dangle" and isinstance(pair, list) and pair:
        pair[draw(st.integers(0, len(pair) - 1))] = draw(
            st.sampled_from(("nope", "", "J.e", "é", "cell9.left"))
        )
    elif op == "repeat":
        bonds.insert(i, _copy(pair))
    elif op == "self" and isinstance(pair, list) and pair:
        bonds[i] = [pair[0], pair[0]]
    else:
        del bonds[i]


# -- commands --------------------------------------------------------------------------

GRIDS = (("1", "0.1"), ("0.5", "0.05"), ("0.2", "0.01"), ("2", "0.5"), ("0.1", "0.1"))
METHODS = ("auto", "exact", "RK45", "DOP853", "Radau", "BDF", "LSODA")


@st.composite
def model_command(draw, info: ModelInfo, path: str) -> list[str]:
    """A command on model file ``path`` that would run if the file were still ``info``."""
    cmds = ("statespace", "statespace", "equations", "simulate", "simulate", "analyze")
    cmds += ("draw", "export")
    if len(info.states) > 10:  # SymPy takes seconds on the wing models: slow, not wrong
        cmds = tuple(c for c in cmds if c != "equations")
    cmd = draw(st.sampled_from(cmds))
    argv = [cmd, path]
    at = [f"--at={info.states[0]}=0.1"] if info.states and not info.linear else []
    if cmd == "statespace":
        argv += draw(st.sampled_from(([], ["--json"]))) + at
    elif cmd == "equations":
        argv += draw(st.sampled_from(([], ["--latex"])))
    elif cmd == "simulate":
        t_end, dt = draw(st.sampled_from(GRIDS))
        spec = draw(st.sampled_from(("1", "step:1", "sine:amp=1,freq=2", "ramp:slope=2", "0")))
        ins = [f"--input=*={spec}"] if info.inputs else []
        argv += [*ins, "--t-end", t_end, "--dt", dt, "--out", "o.csv"]
        if draw(st.booleans()):
            # explicit methods on the stiff wing models are slow, not wrong
            stiff = len(info.states) > 10
            argv += [
                "--method",
                draw(st.sampled_from(METHODS[:2] + METHODS[4:] if stiff else METHODS)),
            ]
    elif cmd == "analyze":
        i = draw(st.sampled_from(info.inputs or ("u",)))
        o = draw(st.sampled_from(info.outputs or ("y",)))
        argv += ["--input", i, "--output", o] + at
        argv += draw(st.sampled_from(([], ["--json"])))
    elif cmd == "draw":
        argv += ["--out", draw(st.sampled_from(("o.svg", "o.png")))]
    else:
        argv += ["--out", "e.toml"]
    return argv


CELL = (EXAMPLES / "cell.toml").read_text(encoding="utf-8")


@st.composite
def model_cases(draw) -> Case:
    """A mutated model file under a command that would run on the original."""
    name = draw(st.sampled_from(sorted(models())))
    info = models()[name]
    text = draw(mutated(info.text, model_pools(info), model_mutation(info)))
    files: list[tuple[str, str | bytes]] = [("m.toml", text), ("cell.toml", CELL)]
    if draw(st.integers(0, 30)) == 0:  # not UTF-8
        files[0] = ("m.toml", text.encode("utf-8")[:40] + b"\xff\xfe" + text.encode("utf-8")[40:])
    argv = tuple(draw(model_command(info, "m.toml")))
    return Case("model", argv, tuple(files), base=(("m.toml", info.text),))


# -- parameter files and --set ---------------------------------------------------------

BUILTIN_PARAMS = ("K_ctl", "w_activation", "flap_arm", "c_aero_wing", "k_root", "V_flight")


@st.composite
def params_cases(draw) -> Case:
    """A mutated ``--params`` file (or ``--set`` value) on a model file or a built-in."""
    target = draw(st.sampled_from(("mass_spring_damper.toml", "dc_motor.toml", "feather", "wing")))
    if target.endswith(".toml"):
        info = models()[target]
        names, model = info.params, "m.toml"
        files: list[tuple[str, str | bytes]] = [("m.toml", info.text)]
        argv_tail = ["--input=*=1"]
    else:
        names, model, files = BUILTIN_PARAMS, target, []
        argv_tail = ["--input=*=0"]
    chosen = draw(st.lists(st.sampled_from(names), min_size=1, max_size=3, unique=True))
    data: dict[str, Any] = {}
    for n in chosen:
        v = draw(st.sampled_from((0.5, 1.0, 2.0)))
        data[n] = {"value": v, "unit": "1", "source": "fuzz"} if draw(st.booleans()) else v
    pools = {"value": st.sampled_from(NUMBERS), "*": st.sampled_from(NUMBERS)}
    text = draw(mutated(to_toml(data), pools))
    files.append(("p.toml", text))
    opts = ["--params", draw(st.sampled_from(("p.toml", "p.toml", "nope.toml", ".")))]
    if draw(st.booleans()):
        n = draw(st.sampled_from(names + ("nope", "")))
        opts += ["--set", f"{n}={draw(st.sampled_from(NUMBER_TEXTS))}"]
    cmd = draw(st.sampled_from(("statespace", "simulate", "export", "models")))
    if cmd == "models":
        if target.endswith(".toml"):
            target = "feather"
        argv = ["models", target, *opts]
    elif cmd == "simulate":
        argv = ["simulate", model, *opts, *argv_tail, "--t-end", "0.2", "--dt", "0.01"]
        argv += ["--out", "o.csv"]
    elif cmd == "export":
        argv = ["export", model, *opts, "--out", "e.toml"]
    else:
        argv = ["statespace", model, *opts]
    return Case("params", tuple(argv), tuple(files), base=(("p.toml", to_toml(data)),))


# -- gust and signal specs -------------------------------------------------------------


def _gust_table() -> dict[str, dict[str, str]]:
    from gustwing.gusts._spec import _KINDS

    return {k: dict(v[0]) for k, v in _KINDS.items()}


GUST_WORDS = {
    "severity": ("light", "moderate", "severe", "LIGHT", "extreme", "", "1"),
    "component": ("u", "v", "w", "x", "W", ""),
    "method": ("filter", "exact", "fft", ""),
    "convention": ("mil-f-8785c", "mil-hdbk-1797", "x"),
}
SEED_TEXTS = ("0", "3", "-1", "1.5", "99999999999999999999999", "1e3", "x", "", "2**64")


@st.composite
def csv_record(draw) -> str:
    """A time record as CSV (``t,value``): valid, or broken."""
    n = draw(st.integers(0, 6))
    rows = [
        (
            draw(st.sampled_from(("0", "0.1", "0.2", "1", "-1", "nan", "1e308", "x", "0.1"))),
            draw(st.sampled_from(("0", "1", "-2.5", "nan", "inf", "1e308", "", "é"))),
        )
        for _ in range(n)
    ]
    if draw(st.booleans()):  # sorted times: a valid record, or nearly
        good = [f"{i * 0.1:.1f}" for i in range(n)]
        rows = [(t, v) for t, (_, v) in zip(good, rows, strict=True)]
    header = draw(st.sampled_from(("t,w\n", "time,value\n", "", "t;w\n", "\ufefft,w\n")))
    sep = draw(st.sampled_from((",", ",", ";", "\t", ",,")))
    return header + "".join(f"{t}{sep}{v}\n" for t, v in rows)


VALID_GUSTS = {
    "one-minus-cosine": {"H": "9", "V": "8"},
    "mil-discrete": {"d": "20", "Vm": "3", "V": "10"},
    "sharp-edged": {"U": "2"},
    "step": {"amp": "1"},
    "constant": {"value": "1"},
    "dryden": {"h": "50", "severity": "moderate", "V": "10"},
    "von-karman": {"sigma": "1.5", "L": "300", "V": "10"},
}
SANE = ("1", "9", "10", "0.5", "50", "0.01", "0.2", "300")
EXTREME = ("1e308", "-1e308", "1e-320", "5e-324", "1e154", "1e-154", "1e300", "1e-300", "0")
EXTREME += ("-0", "-1", "1e400", "nan", "inf", "99999999999999999999")
ODD_KEYS = ("zz", "", "H ", "v", "u_ds", "FG", "é", "AMP", "t_0")
ODD_KINDS = ("", "DRYDEN", "foo", " step", "dryden ", "von_karman", "stp", "Sine", "csv ")


@st.composite
def keyed_spec(draw, kind: str, items: Mapping[str, str], types: Mapping[str, str]) -> str:
    """``kind:key=value,...`` from a valid ``items``, with up to three keys changed."""
    items = dict(items)
    extra: list[str] = []

    def raw(key: str) -> str:
        kind_of = types.get(key, "number")
        if kind_of == "word":
            return draw(st.sampled_from(GUST_WORDS.get(key, ("x", ""))))
        if kind_of == "integer":
            return draw(st.sampled_from(SEED_TEXTS))
        pool = draw(st.sampled_from((SANE, SANE, EXTREME, EXTREME, NUMBER_TEXTS)))
        return draw(st.sampled_from(pool))

    for _ in range(draw(st.integers(0, 3))):
        op = draw(st.sampled_from(("set", "set", "set", "drop", "odd", "twice", "bare", "kind")))
        if op == "set" and types:
            key = draw(st.sampled_from(sorted(types)))
            items[key] = raw(key)
        elif op == "drop" and items:
            del items[draw(st.sampled_from(sorted(items)))]
        elif op == "odd":
            items[draw(st.sampled_from(ODD_KEYS))] = raw("")
        elif op == "twice" and items:
            key = draw(st.sampled_from(sorted(items)))
            extra.append(f"{key}={raw(key)}")
        elif op == "bare" and items:
            first = next(iter(items))
            extra.insert(0, items.pop(first))
        else:
            kind = draw(st.sampled_from(ODD_KINDS))
    body = ",".join(extra[:1] + [f"{k}={v}" for k, v in items.items()] + extra[1:])
    return f"{kind}:{body}"


@st.composite
def gust_spec(draw) -> str:
    """``KIND:key=value,...`` for the gusts: valid ones with a few keys changed."""
    table = _gust_table()
    kind = draw(st.sampled_from((*VALID_GUSTS, "csv")))
    if kind == "csv":
        return draw(st.sampled_from(("csv:g.csv", "csv:path=g.csv", "csv:", "csv:nope.csv")))
    return draw(keyed_spec(kind, VALID_GUSTS[kind], table[kind]))


TIMES = (("1", "0.01"), ("0.5", "0.1"), ("2", "0.05"), ("1", "1"), ("0.1", "0.001"))
BAD_TIMES = ("0", "-1", "nan", "inf", "1e308", "1e-320", "5e-324", "1e9", "1e-9", "x", "0.3")


@st.composite
def grid(draw) -> list[str]:
    """``--t-end T --dt DT``: mostly small and valid, sometimes absurd."""
    t_end, dt = draw(st.sampled_from(TIMES))
    if draw(st.integers(0, 3)) == 0:
        if draw(st.booleans()):
            t_end = draw(st.sampled_from(BAD_TIMES))
        else:
            dt = draw(st.sampled_from(BAD_TIMES))
    return ["--t-end", t_end, "--dt", dt]


@st.composite
def gust_cases(draw) -> Case:
    """``gustwing gust SPEC --t-end T --dt DT [--seed N] --out g.csv [--plot g.png]``."""
    argv = ["gust", draw(gust_spec()), *draw(grid()), "--out", "out.csv"]
    if draw(st.booleans()):
        argv += ["--seed", draw(st.sampled_from(SEED_TEXTS))]
    if draw(st.integers(0, 12)) == 0:
        argv += ["--plot", draw(st.sampled_from(("g.png", "g.svg", "g.xyz")))]
    return Case("gust", tuple(argv), (("g.csv", draw(csv_record())),))


VALID_SIGNALS = {
    "constant": {"value": "1"},
    "step": {"amp": "1", "t0": "0.1"},
    "pulse": {"amp": "1", "t0": "0.1", "width": "0.2"},
    "ramp": {"slope": "2"},
    "sine": {"amp": "1", "freq": "2"},
}
SIGNAL_KEYS = {"t0": "number", "initial": "number", "phase": "number", "offset": "number"}


@st.composite
def signal_spec(draw) -> str:
    """A ``--input`` spec: the test signals and the gusts, with a few keys changed."""
    kind = draw(st.sampled_from((*VALID_SIGNALS, "number", "csv", "gust")))
    if kind == "gust":
        return draw(gust_spec())
    if kind == "csv":
        return draw(st.sampled_from(("csv:s.csv", "csv:s.csv", "csv:", "csv:nope.csv", "csv:.")))
    if kind == "number":
        return draw(st.sampled_from(SANE + NUMBER_TEXTS))
    types = {k: "number" for k in VALID_SIGNALS[kind]} | SIGNAL_KEYS
    return draw(keyed_spec(kind, VALID_SIGNALS[kind], types))


SIGNAL_MODELS = {
    "mass_spring_damper.toml": ("F",),
    "duffing.toml": ("F",),
    "dc_motor.toml": ("V",),
    "wing": ("gust",),
}


@st.composite
def signal_cases(draw) -> Case:
    """``simulate`` with mutated ``--input``, ``--gust``, ``--x0`` and ``--method``."""
    target = draw(st.sampled_from(sorted(SIGNAL_MODELS)))
    files: list[tuple[str, str | bytes]] = [("s.csv", draw(csv_record()))]
    files.append(("g.csv", draw(csv_record())))
    model = target
    if target.endswith(".toml"):
        files.append(("m.toml", models()[target].text))
        model = "m.toml"
    argv = ["simulate", model]
    if target == "wing" and draw(st.booleans()):
        argv += ["--gust", draw(gust_spec())]
    else:
        name = draw(st.sampled_from((*SIGNAL_MODELS[target] * 4, "*", "F*", "nope", "")))
        argv += ["--input", f"{name}={draw(signal_spec())}"]
    if draw(st.integers(0, 3)) == 0:
        state = draw(st.sampled_from(("M.p", "K.q", "nope", "")))
        argv += ["--x0", f"{state}={draw(st.sampled_from(NUMBER_TEXTS))}"]
    if draw(st.integers(0, 2)) == 0:
        argv += ["--method", draw(st.sampled_from((*METHODS, "euler", "", "radau")))]
    argv += [*draw(grid()), "--out", "o.csv"]
    return Case("signal", tuple(argv), tuple(files))


# -- sweep specifications (checked, not run: --limit 0 starts no cluster) ------------

SWEEPS: tuple[dict[str, Any], ...] = (
    {
        "model": "feather",
        "t_end": 0.05,
        "dt": 0.001,
        "parameters": {"K_ctl": [0.10, 0.12]},
        "inputs": {"gust": "step:amp={seed},t0=0.01", "*": 0, "seeds": {"count": 2, "start": 1}},
        "outputs": {"names": ["F_flap", "theta"], "exceed": {"F_flap": [0.005]}},
    },
    {
        "model": "feather",
        "t_end": 0.02,
        "dt": 0.001,
        "samples": 3,
        "seed": 1,
        "parameters": {
            "K_ctl": {"distribution": "uniform", "low": 0.1, "high": 0.2},
            "w_activation": {"distribution": "normal", "mean": 8.0, "std": 1.0, "low": 5.0},
        },
        "inputs": {"gust": "dryden:h=50,severity=moderate,V=10,seed={seed}", "*": 0},
        "outputs": {"names": ["F_flap"], "peak": True, "rms": False, "history": True},
    },
    {
        "model": "wing",
        "options": {"n_modes": 2, "aero": "quasi-steady"},
        "t_end": 0.1,
        "dt": 0.01,
        "method": "auto",
        "parameters": {"k_root": [1.0, 1.2], "c_aero_wing": 0.3},
        "inputs": {"gust": "one-minus-cosine:H=9,V=8"},
        "outputs": {"names": ["z", "F"], "exceed": [0.001]},
    },
)

SWEEP_POOLS: dict[str, st.SearchStrategy] = {
    "model": st.sampled_from(("feather", "wing", "gms", "nope", "", "FEATHER", "m.toml")),
    "distribution": st.sampled_from(("uniform", "loguniform", "normal", "beta", "", "Uniform")),
    "count": st.sampled_from((0, 1, 2, -1, 10**400, 1.5, True, "2")),
    "start": st.sampled_from((0, -1, 2**63, 10**400, 1.5)),
    "samples": st.sampled_from((0, 1, 2, -1, 10**400, 1.5, True)),
    "seed": st.sampled_from((0, 1, -1, 10**400, 1.5, "x")),
    "names": st.lists(
        st.sampled_from(("F_flap", "theta", "z", "F", "nope", "*", "", "feather*"))
    ).map(list),
    "n_modes": st.sampled_from((0, 1, 2, 3, -1, 1.5, 10**400, 1000)),
    "n_feathers": st.sampled_from((0, 1, 2, -1, 1.5, 10**400)),
    "method": st.sampled_from((*METHODS, "euler", "", 1)),
    "gust": st.one_of(st.just("{seed}"), st.just("step:amp={seed}")),
    "t_end": st.sampled_from(NUMBERS),
    "dt": st.sampled_from(NUMBERS),
    "low": st.sampled_from(NUMBERS),
    "high": st.sampled_from(NUMBERS),
    "mean": st.sampled_from(NUMBERS),
    "std": st.sampled_from(NUMBERS),
    "*": st.one_of(st.sampled_from(NUMBERS), st.sampled_from(WORDS)),
}


@st.composite
def sweep_cases(draw) -> Case:
    """A mutated sweep specification, checked by ``gustwing sweep ... --limit 0``."""
    base = draw(st.sampled_from(SWEEPS))
    pools = dict(SWEEP_POOLS)
    pools["gust"] = st.one_of(pools["gust"], signal_spec())
    valid = to_toml(base)
    text = draw(mutated(valid, pools))
    argv = ["sweep", "s.toml", "--out", draw(st.sampled_from(("out", "out", "s.toml", "")))]
    argv += draw(
        st.sampled_from(
            (
                [],
                [],
                ["--workers", "0"],
                ["--workers", "1"],
                ["--scheduler", "tcp://127.0.0.1:1"],
                ["--scheduler", "nope"],
                ["--set", "K_ctl=0.1"],
                ["--set", "K_ctl=1e308"],
                ["--params", "s.toml"],
                ["--feathers", "2"],
                ["--limit", "-1"],
            )
        )
    )
    # the last --limit wins: the spec is checked and its folder prepared, nothing runs
    argv += ["--quiet", "--limit", "0"]
    return Case("sweep", tuple(argv), (("s.toml", text),), base=(("s.toml", valid),))


# -- argument lists --------------------------------------------------------------------

M = "m.toml"
TEMPLATES: tuple[tuple[str, ...], ...] = (
    ("statespace", M),
    ("statespace", M, "--json"),
    ("statespace", "duffing.toml", "--at", "K.q=0.1"),
    ("statespace", "feather", "--json"),
    ("statespace", "wing", "--modes", "1", "--modal", "beam"),
    ("equations", M, "--latex"),
    ("equations", "duffing.toml"),
    ("simulate", M, "--input", "F=step:1.0", "--t-end", "1", "--dt", "0.1", "--out", "o.csv"),
    ("simulate", "duffing.toml", "--input", "F=sine:amp=2,freq=0.5", "--t-end", "0.5")
    + ("--dt", "0.05", "--method", "Radau", "--out", "o.csv"),
    ("simulate", M, "--input", "F=1", "--x0", "K.q=0.1", "--t-end", "1", "--dt", "0.5")
    + ("--out", "o.csv"),
    ("simulate", "feather", "--input", "*=0", "--t-end", "0.1", "--dt", "0.01", "--out", "o.csv"),
    ("analyze", M, "--input", "F", "--output", "x"),
    ("analyze", M, "--input", "F", "--output", "x", "--json"),
    ("analyze", "duffing.toml", "--input", "F", "--output", "x", "--at", "K.q=0.1"),
    ("draw", M, "--out", "o.svg"),
    ("export", "feather", "--out", "e.toml"),
    ("export", M, "--set", "m=3", "--out", "e.toml"),
    ("models",),
    ("models", "feather"),
    ("models", "--json"),
    ("gust", "one-minus-cosine:H=9,V=8", "--t-end", "1", "--dt", "0.01", "--out", "g.csv"),
    ("gust", "dryden:h=50,V=10", "--t-end", "1", "--dt", "0.01", "--seed", "3", "--out", "g.csv"),
)
TOKENS = (
    "--t-end",
    "--dt",
    "--out",
    "--input",
    "--set",
    "--params",
    "--feathers",
    "--modes",
    "--modal",
    "--aero",
    "--stall",
    "--json",
    "--latex",
    "--at",
    "--x0",
    "--method",
    "--gust",
    "--seed",
    "--plot",
    "--help",
    "--version",
    "--max-memory",
    "1K",
    "512M",
    "1.5GiB",
    "--nope",
    "--",
    "-",
    "",
    " ",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1",
    "0",
    "1e-320",
    "5e-324",
    "99999999999999999999",
    "x",
    "é",
    "x" * 5000,
    "F=",
    "=1",
    "F==1",
    "*=1",
    "[=1",
    "K.q=nan",
    "m=1e308",
    "m=1e-320",
    "feather",
    "wing-gms",
    "gms",
    "nope.toml",
    ".",
    "o.csv",
    "o.png",
    "o.pdf",
    "nodir/o.csv",
    "m.toml",
    "statespace",
    "simulate",
    "models",
    "gust",
    "unsteady",
    "beam",
    "step:1",
    "csv:m.toml",
)


@st.composite
def argv_cases(draw) -> Case:
    """A valid argument list with tokens deleted, repeated, swapped, replaced or added."""
    argv = list(draw(st.sampled_from(TEMPLATES)))
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(("delete", "duplicate", "swap", "replace", "replace", "insert")))
        i = draw(st.integers(0, max(len(argv) - 1, 0)))
        if op == "insert" or not argv:
            argv.insert(i, draw(st.sampled_from(TOKENS)))
        elif op == "delete":
            del argv[i]
        elif op == "duplicate":
            argv.insert(i, argv[i])
        elif op == "swap":
            j = draw(st.integers(0, len(argv) - 1))
            argv[i], argv[j] = argv[j], argv[i]
        else:
            argv[i] = draw(st.sampled_from(TOKENS))
    # known to be slow, not wrong: drawing the 129-state built-ins lays out ~600 bonds (18 s)
    assume(not (argv[:1] == ["draw"] and ("gms" in argv or "wing-gms" in argv)))
    files = (
        ("m.toml", models()["mass_spring_damper.toml"].text),
        ("duffing.toml", models()["duffing.toml"].text),
    )
    return Case("argv", tuple(argv), files)


STRATEGIES: dict[str, Callable[[], st.SearchStrategy[Case]]] = {
    "model": model_cases,
    "params": params_cases,
    "gust": gust_cases,
    "signal": signal_cases,
    "sweep": sweep_cases,
    "argv": argv_cases,
}


def strategy(kind: str) -> st.SearchStrategy[Case]:
    """The cases of one kind (see :data:`KINDS`)."""
    return STRATEGIES[kind]()
