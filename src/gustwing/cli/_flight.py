"""``gustwing trim`` and ``gustwing modes``, and the trim start of the other commands."""

from __future__ import annotations

import math

from ..errors import InputError

__all__ = ["cmd_trim", "cmd_modes", "trim_of", "start_from_trim"]


def _trimmed(args, model) -> bool:
    """Whether the model starts from a trim: the built-in ``uav``, or a model file
    exported from it (``gustwing export uav``: the same parameters and inputs)."""
    from ..models import BUILTINS

    b = BUILTINS.get(getattr(args, "model", ""))
    if b is not None and b.trimmed and model.name == b.name:
        return True
    needs = ("m_total", "a_wing", "CL_max", "V_flight")
    return all(n in model.parameters for n in needs) and "delta_e" in model.inputs


def trim_of(args, model):
    """The trim of a trimmed built-in (``uav``), or None for any other model."""
    if not _trimmed(args, model):
        return None
    from ..flight import trim

    return trim(model)


def start_from_trim(args, model, given_x0: dict, given_inputs: set[str]):
    """``(x0, held, note)``: the trim state under the given ``--x0`` values, the trim
    value of every input not given, and the line that says so (for stderr; empty
    for a model without a trim)."""
    if not _trimmed(args, model):
        return given_x0 or None, {}, ""
    unknown = sorted(set(given_x0) - set(model.states))
    if unknown:  # before the trim: a mistake costs no solve
        raise InputError(
            f"--x0 '{unknown[0]}': not a state of {model.name}; its states are: "
            + ", ".join(model.states[:12])
            + (" ..." if len(model.states) > 12 else "")
        )
    tr = trim_of(args, model)
    x0 = dict(tr.state)
    x0.update(given_x0)
    held = {k: v for k, v in tr.inputs.items() if k not in given_inputs}
    nonzero = ", ".join(f"{k} = {v:.6g}" for k, v in held.items() if v != 0.0)
    note = (
        f"{model.name}: started from the trim at V = {tr.V:.4g} m/s (alpha "
        f"{math.degrees(tr.alpha):.3f} deg, gamma {math.degrees(tr.gamma):.3f} deg); "
        f"{len(held)} inputs not given were held at their trim values"
        + (f" ({nonzero}, the others 0)" if nonzero else " (0)")
    )
    return x0, held, note


def _trimmed_model(args):
    from ._main import _load

    model = _load(args)
    if not _trimmed(args, model):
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
