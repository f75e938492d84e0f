"""The paper's figures and tables, reproduced: calibration, simulations, report."""

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

if TYPE_CHECKING:
    from ._calibrate import CALIBRATED_IDS, Calibration, calibrate
    from ._compare import Row, compare, envelope
    from ._paper import PUBLISHED, Published, published
    from ._reproduce import FIGURES, Reproduction, reproduce

# Matplotlib and the whole engine load on first use: `import gustwing.experiments` stays cheap
__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "CALIBRATED_IDS": "._calibrate",
        "Calibration": "._calibrate",
        "calibrate": "._calibrate",
        "Row": "._compare",
        "compare": "._compare",
        "envelope": "._compare",
        "PUBLISHED": "._paper",
        "Published": "._paper",
        "published": "._paper",
        "FIGURES": "._reproduce",
        "Reproduction": "._reproduce",
        "reproduce": "._reproduce",
    },
)

__all__ = [
    "CALIBRATED_IDS",
    "FIGURES",
    "PUBLISHED",
    "Calibration",
    "Published",
    "Reproduction",
    "Row",
    "calibrate",
    "compare",
    "envelope",
    "published",
    "reproduce",
]
