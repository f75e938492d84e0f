"""``gustwing trim`` and ``gustwing modes``, and the trim start of the other commands."""

from __future__ import annotations

import math
import sys

from ..errors import InputError

__all__ = ["cmd_trim", "cmd_modes", "trim_of", "start_from_trim"]


def trim_of(args, model):
    """The trim of a trimmed built-in (``uav``), or None for any other model."""
    from ..models import BUILTINS

    b = BUILTINS.get(getattr(args, "model", ""))
    if b is None or not b.trimmed or model.name != b.name:
        return None
    from ..flight import trim

    return trim(model)


def start_from_trim(args, model, given_x0: dict, given_inputs: set[str]):
    """``(x0, held)``: the trim state under the given ``--x0`` values, and the trim
    value of every input not given; one line on stderr says so."""
    tr = trim_of(args, model)
    if tr is None:
        return given_x0 or None, {}
    x0 = dict(tr.state)
    x0.update(given_x0)
    held = {k: v for k, v in tr.inputs.items() if k not in given_inputs}
    nonzero = ", ".join(f"{k} = {v:.6g}" for k, v in held.items() if v != 0.0)
    print(
        f"{model.name}: starting from the trim at V = {tr.V:.4g} m/s (alpha "
        f"{math.degrees(tr.alpha):.3f} deg, gamma {math.degrees(tr.gamma):.3f} deg); "
        f"{len(held)} inputs not given are held at their trim values"
        + (f" ({nonzero}, the others 0)" if nonzero else " (0)"),
        file=sys.stderr,
    )
    return x0, held


def _trimmed_model(args):
    from ._main import _load

    model = _load(args)
    if trim_of(args, model) is None and "V_flight" not in model.parameters:
        raise InputError(
            f"'{args.model}': trim applies to the flying UAV ('uav'), not to this model"
        )
    return model


def cmd_trim(args) -> int:
    """Print the steady glide (or its JSON)."""
    from ..flight import trim

    tr = trim(_trimmed_model(args))
    print(tr.to_json() if args.json else tr.to_text())
    return 0


def cmd_modes(args) -> int:
    """Print the named modes at the trim (or their JSON)."""
    from ..flight import modes

    md = modes(_trimmed_model(args))
    print(md.to_json() if args.json else md.to_text())
    return 0
