"""Export a gustwing model as an FMI 2.0 FMU (Model Exchange or Co-Simulation).

The model's compiled functions (:mod:`gustwing.bondgraph._compiled`: the
parameter pre-computation ``pre``/``ext`` and the hot ``rhs``/``output``) are
written as C by CasADi's code generator, wrapped in the FMI 2.0 C interface of
:mod:`gustwing.fmi._template`, compiled with the system C compiler into
``binaries/<platform>/<id>.so`` and zipped with ``modelDescription.xml`` and the
C sources (``sources/``, listed in the description, so that the FMU can be
rebuilt for another platform).

The FMU's variables: every parameter the model's structure uses (causality
``parameter``, variability ``fixed``: settable before initialisation, with its
unit and description from the parameter table; one gustwing derives from
others is a ``local`` constant), every input (``input``, start
0), every output (``output``), every state (``local``, start 0) and its
derivative ``der(state)``. Constant sources of the bond graph stay constants.
"""

from __future__ import annotations

import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from .._io import atomic_path
from ..errors import InputError, ModelError

__all__ = ["export_fmu", "platform_folder"]


def platform_folder() -> str:
    """FMI 2.0's name of this platform's binaries folder (``linux64``, ``win64``, ...)."""
    bits = "64" if sys.maxsize > 2**32 else "32"
    system = {"Linux": "linux", "Darwin": "darwin", "Windows": "win"}.get(platform.system())
    if system is None:
        raise ModelError(f"fmu: no FMI 2.0 platform name for {platform.system()}")
    return system + bits


def _identifier(name: str) -> str:
    """A C identifier from the model's name (``mass-spring-damper`` -> ``mass_spring_damper``)."""
    out = "".join(ch if ch.isascii() and ch.isalnum() else "_" for ch in name) or "model"
    return out if not out[0].isdigit() else "m_" + out


def _numbers(values) -> str:
    vals = [f"{float(v):.17g}" for v in np.asarray(values, dtype=float).ravel()]
    return ", ".join(vals) if vals else "0"


def _model_c(cm, folder: Path) -> str:
    """CasADi's C for ``gw_pre``, ``gw_ext``, ``gw_rhs`` and ``gw_out``; the file name.

    Every argument and result is dense: generated code passes a sparse vector as
    its nonzeros only, and the wrapper hands plain arrays from one function to
    the next (the wing's ``q`` has 1471 nonzeros of 1602)."""
    import casadi as ca

    fns = cm.functions
    wrap = []
    for name, fn, n_out in (
        ("gw_pre", fns.pre, 2),
        ("gw_ext", fns.ext, 1),
        ("gw_rhs", fns.rhs, 1),
        ("gw_out", fns.output, 1),
    ):
        args = [ca.MX.sym(fn.name_in(i), *fn.size_in(i)) for i in range(fn.n_in())]
        outs = fn.call(args)
        wrap.append(ca.Function(name, args, [ca.densify(o) for o in outs[:n_out]]))
    cg = ca.CodeGenerator("model.c", {"with_header": False})
    for f in wrap:
        cg.add(f)
    cg.generate(str(folder) + os.sep)
    return "model.c"


def _derived(p) -> bool:
    """A parameter gustwing computes from others (``source = "derived"``)."""
    return getattr(p, "source", "") == "derived"


def _description(model, cm, prog, ident: str, guid: str, kind: str = "me") -> str:
    """``modelDescription.xml`` (FMI 2.0)."""
    from .. import __version__

    params = model.parameters
    rows: list[str] = []
    names: list[str] = []
    units: set[str] = set()

    def var(name, vr, causality, variability, real, description="", initial=None):
        names.append(name)
        extra = f" initial={quoteattr(initial)}" if initial else ""
        desc = f" description={quoteattr(description)}" if description else ""
        rows.append(
            f'    <ScalarVariable name={quoteattr(name)} valueReference="{vr}" '
            f'causality="{causality}" variability="{variability}"{extra}{desc}>'
            f"<Real{real}/></ScalarVariable>"
        )

    vr = 0
    for n, v in zip(prog.params, cm.p, strict=True):
        p = params.get(n)
        unit = getattr(p, "unit", "") if p is not None else ""
        attr = f' start="{float(v):.17g}"'
        if unit:
            units.add(unit)
            attr += f" unit={quoteattr(unit)}"
        desc = getattr(p, "description", "") or ""
        if _derived(p):  # computed from others by gustwing: a constant of the FMU
            var(n, vr, "local", "constant", attr, f"derived: {desc}", "exact")
        else:
            var(n, vr, "parameter", "fixed", attr, desc, "exact")
        vr += 1
    for n in cm.inputs:
        var(n, vr, "input", "continuous", ' start="0"')
        vr += 1
    first_out = len(rows) + 1
    for n in cm.outputs:
        var(n, vr, "output", "continuous", "")
        vr += 1
    first_state = len(rows) + 1
    for n in cm.states:
        var(n, vr, "local", "continuous", ' start="0"', "state", "exact")
        vr += 1
    first_der = len(rows) + 1
    for i, n in enumerate(cm.states):
        var(f"der({n})", vr, "local", "continuous", f' derivative="{first_state + i}"')
        vr += 1
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ModelError(f"fmu: a variable name is used twice: {dup[0]}")
    outs = "".join(f'<Unknown index="{first_out + i}"/>' for i in range(len(cm.outputs)))
    ders = "".join(f'<Unknown index="{first_der + i}"/>' for i in range(len(cm.states)))
    unit_xml = "".join(f"<Unit name={quoteattr(u)}/>" for u in sorted(units))
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(model.name)} '
        f'guid="{guid}" generationTool="gustwing {__version__}" '
        'numberOfEventIndicators="0" variableNamingConvention="flat">\n'
        + (
            f'  <ModelExchange modelIdentifier="{ident}" canGetAndSetFMUstate="false" '
            'canSerializeFMUstate="false" providesDirectionalDerivative="false">\n'
            '    <SourceFiles><File name="fmu.c"/><File name="model.c"/></SourceFiles>\n'
            "  </ModelExchange>\n"
            if kind == "me"
            else f'  <CoSimulation modelIdentifier="{ident}" '
            'canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="false" '
            'canSerializeFMUstate="false" providesDirectionalDerivative="false">\n'
            '    <SourceFiles><File name="fmu.c"/><File name="model.c"/></SourceFiles>\n'
            "  </CoSimulation>\n"
        )
        + (f"  <UnitDefinitions>{unit_xml}</UnitDefinitions>\n" if unit_xml else "")
        + "  <ModelVariables>\n"
        + "\n".join(rows)
        + "\n  </ModelVariables>\n  <ModelStructure>\n"
        + (f"    <Outputs>{outs}</Outputs>\n" if outs else "")
        + (f"    <Derivatives>{ders}</Derivatives>\n" if ders else "")
        + (f"    <InitialUnknowns>{outs}{ders}</InitialUnknowns>\n" if outs or ders else "")
        + "  </ModelStructure>\n</fmiModelDescription>\n"
    )


def export_fmu(
    model, path: str | os.PathLike, *, kind: str = "me", compiler: str | None = None
) -> Path:
    """Write ``model`` (a built bond graph) as an FMI 2.0 FMU.

    Parameters
    ----------
    model : Model
        Linear or nonlinear; its compiled form is what the FMU runs.
    path : path
        The ``.fmu`` to write (a temporary file renamed into place: nothing
        half-written is left).
    kind : {"me", "cs"}
        Model Exchange (the importer integrates), or Co-Simulation: inside, an
        adaptive Dormand-Prince 5(4) integrator at the experiment's tolerance
        (rtol, and 1e-2 rtol absolute; default 1e-8), the inputs held over
        each communication step.
    compiler : str, optional
        The C compiler (default: ``$CC``, else ``cc``).

    Raises
    ------
    InputError
        The path does not end in ``.fmu`` or its folder does not exist; no C
        compiler is found.
    ModelError
        The C code does not compile (the compiler's last line says why).
    """
    from ..bondgraph._compiled_graph import encode
    from ._template import C_SOURCE

    out = Path(path)
    if kind not in ("me", "cs"):
        raise InputError(f"fmu: kind must be 'me' or 'cs', found {kind!r}")
    if out.suffix.lower() != ".fmu":
        raise InputError(f"--fmu {out}: expected a file name ending in .fmu")
    if not out.parent.is_dir():
        raise InputError(f"--fmu {out}: the folder {out.parent} does not exist")
    cc = compiler or os.environ.get("CC") or "cc"
    if shutil.which(cc) is None:
        raise InputError(f"fmu: no C compiler '{cc}' found (set CC, or install gcc or clang)")
    cm = model.compiled()
    prog = encode(model._structure)
    fns = cm.functions
    n_x, n_u, n_y = fns.sizes[:3]
    n_p, n_c, n_k, n_q, n_r = fns.sizes[4:9]
    ident = _identifier(model.name)
    key = hashlib.sha256((fns.key + repr(cm.p.tolist())).encode()).hexdigest()
    guid = "{" + str(uuid.UUID(key[:32])) + "}"
    from .. import __version__

    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        src = t / "sources"
        src.mkdir()
        model_c = _model_c(cm, src)
        (src / "fmu.c").write_text(
            C_SOURCE.format(
                name=model.name.replace("*/", "* /"),
                version=__version__,
                model_c=model_c,
                model_id=ident,
                n_p=n_p,
                n_u=n_u,
                n_y=n_y,
                n_x=n_x,
                n_c=n_c,
                n_k=n_k,
                n_q=n_q,
                n_r=n_r,
                p0=_numbers(cm.p),
                x0=_numbers(np.zeros(n_x)),
                c=_numbers(prog.c),
                k=_numbers(prog.k),
                guid=guid,
                settable=", ".join(
                    "0" if _derived(model.parameters.get(n)) else "1" for n in prog.params
                )
                or "0",
            ),
            encoding="utf-8",
        )
        (t / "modelDescription.xml").write_text(
            _description(model, cm, prog, ident, guid, kind), encoding="utf-8"
        )
        bins = t / "binaries" / platform_folder()
        bins.mkdir(parents=True)
        ext = {"linux": ".so", "darwin": ".dylib", "win": ".dll"}[platform_folder()[:-2]]
        # only the fmi2 entry points leave the library: two gustwing FMUs in one
        # process must not share gw_rhs (CasADi's export macro emptied, the rest hidden)
        cmd = [cc, "-shared", "-fPIC", "-O1", "-fvisibility=hidden", "-DCASADI_SYMBOL_EXPORT="]
        cmd += ["-o", str(bins / (ident + ext))]
        cmd += [str(src / "fmu.c"), str(src / model_c), "-lm"]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or ["(no message)"])[-1]
            raise ModelError(f"fmu: the C compiler failed: {last}")
        with atomic_path(out) as tmp_fmu, zipfile.ZipFile(tmp_fmu, "w", zipfile.ZIP_DEFLATED) as z:
            for f in sorted(t.rglob("*")):
                if f.is_file():
                    z.write(f, f.relative_to(t).as_posix())
    return out
