"""Model-file texts shared by the command-line tests: valid files to break one line of."""

from __future__ import annotations

#: The mass-spring-damper as a model file (m = 2 kg, k = 4 N/m, b = 0.5 N s/m).
MSD = """
name = "msd"
bonds = [["F", "J"], ["J", "M"], ["J", "K"], ["J", "B"]]
[parameters]
m = 2.0
[elements]
F = { kind = "Se", input = "F" }
J = { kind = "1" }
M = { kind = "I", value = "m" }
K = { kind = "C", value = 0.25 }
B = { kind = "R", value = 0.5 }
[outputs]
x = "K.q"
"""


def variant(old: str, new: str, text: str = MSD) -> str:
    """``text`` with ``old`` replaced by ``new`` (``old`` must be in it)."""
    assert old in text
    return text.replace(old, new)
