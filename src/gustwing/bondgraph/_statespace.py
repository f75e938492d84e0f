"""The frozen state-space result of a derivation."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from ..errors import ModelError

__all__ = ["StateSpace"]


def _frozen(a: Any, shape: tuple[int, int]) -> np.ndarray:
    arr = np.array(a, dtype=float).reshape(shape)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class StateSpace:
    """A linear time-invariant model ``dx/dt = A x + B u``, ``y = C x + D u``.

    Attributes
    ----------
    A, B, C, D : numpy.ndarray
        The state, input, output and feed-through matrices (read-only), in SI
        units of the states, inputs and outputs they relate.
    states, inputs, outputs : tuple of str
        Names of the states (``"M.p"``, ``"K.q"``), inputs and outputs, in the
        order of the rows/columns of the matrices.
    dependent : mapping of str to mapping of str to float
        States of storage elements in derivative causality, each expressed as a
        linear combination of the independent states (``{"M2.p": {"M1.p": 1.5}}``).
    name : str
        Name of the model this came from.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    dependent: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    name: str = "model"

    def __post_init__(self) -> None:
        n, m, p = len(self.states), len(self.inputs), len(self.outputs)
        object.__setattr__(self, "states", tuple(self.states))
        object.__setattr__(self, "inputs", tuple(self.inputs))
        object.__setattr__(self, "outputs", tuple(self.outputs))
        for key, shape in (("A", (n, n)), ("B", (n, m)), ("C", (p, n)), ("D", (p, m))):
            raw = np.asarray(getattr(self, key), dtype=float)
            if raw.size != shape[0] * shape[1]:
                raise ModelError(
                    f"state space: {key} must be {shape[0]}x{shape[1]}, found {raw.shape}"
                )
            object.__setattr__(self, key, _frozen(raw, shape))
        dep = {k: MappingProxyType(dict(v)) for k, v in dict(self.dependent).items()}
        object.__setattr__(self, "dependent", MappingProxyType(dep))

    # -- selection -------------------------------------------------------------
    def _index(self, kind: str, names: tuple[str, ...], name: str) -> int:
        try:
            return names.index(name)
        except ValueError:
            raise ModelError(
                f"{self.name}: unknown {kind} '{name}'; expected one of: "
                + (", ".join(names) if names else "(none)")
            ) from None

    def input_index(self, name: str) -> int:
        """Index of input ``name`` (raises ``ModelError`` listing the inputs)."""
        return self._index("input", self.inputs, name)

    def output_index(self, name: str) -> int:
        """Index of output ``name`` (raises ``ModelError`` listing the outputs)."""
        return self._index("output", self.outputs, name)

    def state_index(self, name: str) -> int:
        """Index of state ``name`` (raises ``ModelError`` listing the states)."""
        return self._index("state", self.states, name)

    def subsystem(
        self, inputs: list[str] | None = None, outputs: list[str] | None = None
    ) -> StateSpace:
        """The same dynamics with only the named inputs and outputs, in that order."""
        ii = (
            [self.input_index(i) for i in inputs]
            if inputs is not None
            else list(range(len(self.inputs)))
        )
        oo = (
            [self.output_index(o) for o in outputs]
            if outputs is not None
            else list(range(len(self.outputs)))
        )
        return StateSpace(
            self.A,
            self.B[:, ii],
            self.C[oo, :],
            self.D[np.ix_(oo, ii)],
            self.states,
            tuple(self.inputs[i] for i in ii),
            tuple(self.outputs[o] for o in oo),
            self.dependent,
            self.name,
        )

    @property
    def n_states(self) -> int:
        """Number of (independent) states."""
        return len(self.states)

    def to_control(self):
        """The model as a :class:`control.StateSpace` with the same names."""
        import control

        return control.ss(
            self.A,
            self.B,
            self.C,
            self.D,
            states=list(self.states) or None,
            inputs=list(self.inputs) or None,
            outputs=list(self.outputs) or None,
            name=self.name,
        )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary (keys: states, inputs, outputs, A, B, C, D, dependent)."""
        return {
            "name": self.name,
            "states": list(self.states),
            "inputs": list(self.inputs),
            "outputs": list(self.outputs),
            "A": self.A.tolist(),
            "B": self.B.tolist(),
            "C": self.C.tolist(),
            "D": self.D.tolist(),
            "dependent": {k: dict(v) for k, v in self.dependent.items()},
        }

    def to_json(self) -> str:
        """The model as one JSON object (see :meth:`to_dict`)."""
        return json.dumps(self.to_dict())

    def _repr_html_(self) -> str:
        """Notebook display: sizes, names and the poles table."""
        from .._display import html_block, names_html, roots_html
        from .._roots import root_table

        poles = root_table(np.linalg.eigvals(self.A), "poles") if self.A.size else None
        tex = self._repr_latex_()
        # notebooks show the HTML of an object that has both: the equations go in it
        # too, typeset by the notebook's MathJax
        eq = "<p>$" + tex.strip("$") + "$</p>" if tex else ""
        return html_block(
            f"state space '{self.name}': {self.n_states} states, {len(self.inputs)} "
            f"inputs, {len(self.outputs)} outputs",
            names_html("states", self.states),
            names_html("inputs", self.inputs),
            names_html("outputs", self.outputs),
            roots_html(poles) if poles is not None else "",
            eq,
        )

    def _repr_latex_(self) -> str | None:
        """Notebook display of a small model's equations (up to 6 states, 4 inputs
        and 4 outputs); None for a larger one (its HTML shows instead)."""
        if self.n_states > 6 or len(self.inputs) > 4 or len(self.outputs) > 4:
            return None

        if self.n_states == 0 or not self.inputs or not self.outputs:
            return None

        def num(v: float) -> str:
            text = f"{v:.4g}"
            if "e" in text:
                mant, exp = text.split("e")
                text = mant + r" \times 10^{" + str(int(exp)) + "}"
            return text

        def mat(m: np.ndarray) -> str:
            body = r" \\ ".join(" & ".join(num(v) for v in row) for row in m)
            return r"\begin{bmatrix}" + body + r"\end{bmatrix}"

        special = {c: "\\" + c for c in "#%&{}$_"}
        special.update({"^": r"\^{}", "\\": r"\backslash{}", "~": r"\sim{}"})

        def name(n: str) -> str:
            return r"\mathrm{" + "".join(special.get(c, c) for c in n) + "}"

        def vec(names) -> str:
            items = r" \\ ".join(name(n) for n in names)
            return r"\begin{bmatrix}" + items + r"\end{bmatrix}"

        x, u, y = vec(self.states), vec(self.inputs), vec(self.outputs)
        return (
            r"$\begin{aligned}\frac{d}{dt}"
            + x
            + " &= "
            + mat(self.A)
            + x
            + " + "
            + mat(self.B)
            + u
            + r" \\ "
            + y
            + " &= "
            + mat(self.C)
            + x
            + " + "
            + mat(self.D)
            + u
            + r"\end{aligned}$"
        )

    def __str__(self) -> str:
        def block(title: str, mat: np.ndarray, rows: tuple[str, ...], cols: tuple[str, ...]) -> str:
            if mat.size == 0:
                return f"{title}: (empty)"
            w = 12
            head = " " * w + "".join(f"{c[: w - 1]:>{w}}" for c in cols)
            lines = [f"{title}:", head]
            for r, row in zip(rows, mat, strict=True):
                lines.append(f"{r[: w - 1]:<{w}}" + "".join(f"{v:>{w}.5g}" for v in row))
            return "\n".join(lines)

        parts = [
            f"state space of '{self.name}': {self.n_states} states, "
            f"{len(self.inputs)} inputs, {len(self.outputs)} outputs",
            block("A", self.A, self.states, self.states),
            block("B", self.B, self.states, self.inputs),
            block("C", self.C, self.outputs, self.states),
            block("D", self.D, self.outputs, self.inputs),
        ]
        if self.dependent:
            dep = "; ".join(
                f"{k} = " + " + ".join(f"{c:.6g}*{s}" for s, c in v.items())
                for k, v in self.dependent.items()
            )
            parts.append(f"dependent states (derivative causality): {dep}")
        return "\n\n".join(parts)
