"""The result of a simulation: time histories of states, outputs and inputs."""

from __future__ import annotations

import csv
import os
import secrets
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError, ModelError

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["SimulationResult"]


def _frozen(a: object, rows: int, names: tuple[str, ...], what: str) -> np.ndarray:
    arr = np.array(a, dtype=float)
    if arr.ndim == 1 and len(names) == 1:
        arr = arr.reshape(-1, 1)
    if arr.size == 0 and rows * len(names) == 0:
        arr = arr.reshape(rows, len(names))
    if arr.shape != (rows, len(names)):
        raise ModelError(
            f"simulation result: {what} must be {rows}x{len(names)} "
            f"(times x {what} names), found {arr.shape}"
        )
    arr.setflags(write=False)
    return arr


# eq=False: the fields are arrays, whose == is elementwise (and unhashable)
@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Time histories from :func:`~gustwing.simulate.simulate`.

    Attributes
    ----------
    t : numpy.ndarray
        Times (s), shape ``(n_t,)``.
    x, y, u : numpy.ndarray
        States, outputs and inputs at those times, shapes ``(n_t, n_states)``,
        ``(n_t, n_outputs)``, ``(n_t, n_inputs)``, in SI units. Inputs are the
        values applied from each time on (the right limit at a switch).
    states, outputs, inputs : tuple of str
        Names of the columns of ``x``, ``y`` and ``u``.
    name : str
        Name of the simulated model.
    method : str
        How it was computed: ``"exact-zoh"``, ``"exact-foh"``,
        ``"exact-zoh+foh"`` (exact discretisation, per-input hold), ``"cvodes"``
        (the compiled model by CasADi's CVODES) or the
        :func:`scipy.integrate.solve_ivp` method (``"LSODA"``, ``"RK45"``, ...).

    All arrays are read-only.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    states: tuple[str, ...]
    outputs: tuple[str, ...]
    inputs: tuple[str, ...]
    name: str = "model"
    method: str = ""

    def __post_init__(self) -> None:
        t = np.array(self.t, dtype=float).reshape(-1)
        t.setflags(write=False)
        object.__setattr__(self, "t", t)
        for names in ("states", "outputs", "inputs"):
            object.__setattr__(self, names, tuple(getattr(self, names)))
        for key, names in (("x", self.states), ("y", self.outputs), ("u", self.inputs)):
            what = {"x": "states", "y": "outputs", "u": "inputs"}[key]
            object.__setattr__(self, key, _frozen(getattr(self, key), t.size, names, what))

    @property
    def names(self) -> tuple[str, ...]:
        """All column names: outputs, then states, then inputs."""
        return self.outputs + self.states + self.inputs

    def __getitem__(self, name: str) -> np.ndarray:
        """Time history of the output, state or input ``name`` (looked up in that order).

        Raises
        ------
        ModelError
            No output, state or input has that name; the message lists them.
        """
        for names, arr in ((self.outputs, self.y), (self.states, self.x), (self.inputs, self.u)):
            if name in names:
                return arr[:, names.index(name)]
        raise ModelError(
            f"{self.name}: no output, state or input named {name!r}; expected one of: "
            + (", ".join(self.names) if self.names else "(none)")
        )

    def to_csv(self, path: str | Path) -> Path:
        """Write the result as CSV: a header, then columns t, outputs, states, inputs.

        The file is written to a temporary file in the same folder and then
        renamed over ``path``, so a reader never sees a half-written file and
        an existing file survives a failed write.

        Parameters
        ----------
        path : str or pathlib.Path
            Destination file; its folder must exist.

        Returns
        -------
        pathlib.Path
            The path written.

        Raises
        ------
        InputError
            The folder does not exist or cannot be written.
        """
        path = Path(path)
        folder = path.parent if str(path.parent) else Path(".")
        if not folder.is_dir():
            raise InputError(f"to_csv: folder '{folder}' does not exist", str(path))
        data = np.column_stack([self.t, self.y, self.x, self.u])
        tmp = folder / f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp"
        try:
            # os.open with mode 0o666 honours the umask (mkstemp would force 0o600)
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except OSError as err:
            raise InputError(
                f"to_csv: cannot write in folder '{folder}': {err}", str(path)
            ) from None
        try:
            with os.fdopen(fd, "w", newline="", encoding="utf-8") as fh:
                csv.writer(fh).writerow(("t", *self.names))
                # 17 significant digits: a float64 read back is the same number
                np.savetxt(fh, data, delimiter=",", fmt="%.17g")
            os.replace(tmp, path)
        except BaseException:
            # leave nothing half-written behind, whatever went wrong
            tmp.unlink(missing_ok=True)
            raise
        return path

    def _repr_html_(self) -> str:
        """Notebook display: what was run, the names, and a plot of (up to six) outputs."""
        from .._display import figure_html, html_block, names_html

        shown = (self.outputs or self.states)[:6]
        return html_block(
            f"simulation of '{self.name}': {self.t.size} samples from {self.t[0]:g} to "
            f"{self.t[-1]:g} s ({self.method})",
            names_html("outputs", self.outputs),
            names_html("states", self.states),
            names_html("inputs", self.inputs),
            figure_html(self.plot(names=shown).figure) if shown else "",
        )

    def plot(self, ax: Axes | None = None, names: Sequence[str] | None = None) -> Axes:
        """Plot time histories against time.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; by default a new :class:`matplotlib.figure.Figure`
            (not attached to pyplot) is made, reachable as ``ax.figure``.
        names : sequence of str, optional
            Outputs, states or inputs to plot; by default all outputs, or all
            states if there are no outputs.

        Returns
        -------
        matplotlib.axes.Axes
            The axes drawn on. Nothing is shown.
        """
        if ax is None:
            from matplotlib.figure import Figure

            ax = Figure().add_subplot()
        if names is None:
            names = self.outputs or self.states
        elif isinstance(names, str):
            names = (names,)
        for n in names:
            ax.plot(self.t, self[n], label=n)
        ax.set_xlabel("time [s]")
        ax.set_title(self.name)
        if names:
            ax.legend()
        return ax
