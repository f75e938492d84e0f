"""A controller designed on the linearised uav, closed around the nonlinear uav
itself (compiled, CVODES): at small amplitude (a 1 cm/s 1-cosine gust on every
gust input at once, as the design model has it) the nonlinear loop's load
factor and coil command follow the linear closed loop's to 1 % of their peaks:
6.2e-3 and 1.2e-3 measured. The gust's square terms would be about 1e-3 (1 cm/s
against 8 m/s) and the solvers' rtol 1e-8 far less; what makes the load
factor's 6e-3 is not traced, so the bound is that measurement's 1.6 times."""

from __future__ import annotations

import numpy as np
import pytest

from gustwing.control import controlled, design_record, h2, plant
from gustwing.control._loop import outputs_at
from gustwing.flight import trim
from gustwing.models import builtin, default_parameters
from gustwing.simulate import simulate

GUST = "one-minus-cosine:H=3.125,U_ds=0.01,V=8,t0=0.1"


@pytest.mark.slow
def test_the_nonlinear_loop_is_the_linear_one_at_small_amplitude() -> None:
    m = builtin("uav", default_parameters().updated({"K_ctl": 0.0})).build()
    tr = trim(m)
    ss = m.linearize(dict(tr.state), dict(tr.inputs))
    gusts = [n for n in ss.inputs if n.endswith("gust")]
    p = plant(
        ss,
        disturbances=["*gust"],
        controls=["wing_left.feather*.i_cmd", "wing_right.feather*.i_cmd"],
        measurements=["wing_left.feather*.V_pzt", "wing_right.feather*.V_pzt", "nz", "q"],
        performance=["nz"],
        effort=0.1,
        noise=0.01,
    )
    d = h2(p, order=30)
    y0 = outputs_at(m, tr.state, tr.inputs)
    cl = controlled(m, design_record(p, d, outputs=y0, inputs=dict(tr.inputs)))
    inputs = {n: v for n, v in tr.inputs.items() if n in cl.inputs}
    inputs.update({n: GUST for n in gusts})
    kw = {"t_end": 1.5, "dt": 0.005}
    got = simulate(cl, inputs, x0=dict(tr.state), rtol=1e-8, atol=1e-11, **kw)
    lin = d.closed_loop
    ins = {n: (GUST if n == "w:*gust" else 0.0) for n in lin.inputs}
    ref = simulate(lin, ins, **kw)
    dnz = got["nz"] - y0["nz"]
    want = ref.y[:, 0]
    assert np.max(np.abs(want)) > 1e-4
    assert np.max(np.abs(dnz - want)) <= 0.01 * np.max(np.abs(want))
    cmd = got["controller.wing_left.feather*.i_cmd.applied"]
    want_u = ref.y[:, 1] / p.effort
    assert np.max(np.abs(cmd - want_u)) <= 0.01 * np.max(np.abs(want_u))
