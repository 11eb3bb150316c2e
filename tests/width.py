"""The width check shared by the block tests: a block of width k gives each
sample exactly what the same block of width 1 gives that sample alone.

A block's ports are component-major (drake_quad.plants.width): entry i of
sample j at i k + j. :func:`assert_width_matches` builds the block at width
k and once per sample at width 1, gives both the same per-sample inputs and
initial state, and compares, sample by sample, every vector output port,
the time derivatives and, after simulating both for ``advance`` seconds
(every event the block declares fires), the state and the outputs again.
Not a test module (no ``test_`` prefix): the block tests import it.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.analysis import (
    ApplySimulatorConfig, Simulator, SimulatorConfig)
from pydrake.systems.framework import LeafSystem, PortDataType


def stack(per_sample) -> np.ndarray:
    """The component-major vector of a (k, size) array of per-sample
    values (row j: sample j)."""
    return np.asarray(per_sample, dtype=float).T.ravel()


def column(value, j: int, k: int) -> np.ndarray:
    """Sample ``j``'s entries of a component-major vector of width ``k``."""
    return np.asarray(value).reshape(-1, k)[:, j]


def _vector_outputs(system):
    return [system.get_output_port(i) for i in range(system.num_output_ports())
            if system.get_output_port(i).get_data_type()
            == PortDataType.kVectorValued]


def _fix_inputs(system, context, inputs: dict, samples) -> None:
    for name, values in inputs.items():
        values = np.asarray(values, dtype=float)
        system.GetInputPort(name).FixValue(context, stack(values[samples]))


def _states(system, context) -> dict:
    """The leaf's state vectors by kind (continuous, discrete group i)."""
    out = {}
    if not isinstance(system, LeafSystem):
        return out
    if context.num_continuous_states():
        out["continuous"] = context.get_continuous_state_vector().CopyToVector()
    for i in range(context.num_discrete_state_groups()):
        out[f"discrete[{i}]"] = context.get_discrete_state(i).CopyToVector()
    return out


def _compare(what, got, want, j, k, rtol, atol) -> None:
    np.testing.assert_allclose(
        column(got, j, k), want, rtol=rtol, atol=atol,
        err_msg=f"{what} of sample {j} (width {k}) differs from the same "
                "sample at width 1")


def assert_width_matches(make, k: int, *, inputs: dict | None = None,
                         set_state=None, advance: float = 0.0,
                         time_step: float = 1e-3, rtol: float = 0.0, atol: float = 0.0,
                         compare_extra=None) -> None:
    """Checks ``make(samples)`` (the block for the sample indices
    ``samples``: ``list(range(k))`` for the batch, ``[j]`` for sample j
    alone) at width k against width 1, sample by sample.

    ``inputs``: {input port name: (k, size) per-sample values}, fixed on
    both; ``set_state(system, context, samples)``: puts the samples'
    initial state into a context (None: the default context); ``advance``
    [s]: simulate both that long and compare again (0: no simulation),
    fixed-step RK2 at ``time_step`` [s] (an error-controlled step would
    follow the batch's worst sample, so only fixed steps compare);
    ``rtol``/``atol``: 0 means bit for bit; ``compare_extra(batch,
    batch_context, single, single_context, j)``: any further comparison
    (abstract state, accessors). Raises AssertionError naming the port,
    the sample and the width.
    """
    inputs = {} if inputs is None else inputs
    everyone = list(range(k))
    batch = make(everyone)
    bctx = batch.CreateDefaultContext()
    _fix_inputs(batch, bctx, inputs, everyone)
    if set_state is not None:
        set_state(batch, bctx, everyone)
    singles = []
    for j in everyone:
        single = make([j])
        sctx = single.CreateDefaultContext()
        _fix_inputs(single, sctx, inputs, [j])
        if set_state is not None:
            set_state(single, sctx, [j])
        singles.append((single, sctx))

    def check(stage):
        for port in _vector_outputs(batch):
            got = port.Eval(bctx)
            for j, (single, sctx) in enumerate(singles):
                want = single.GetOutputPort(port.get_name()).Eval(sctx)
                _compare(f"{stage}: output {port.get_name()!r}", got, want, j,
                         k, rtol, atol)
        if bctx.num_continuous_states():
            got = batch.EvalTimeDerivatives(bctx).CopyToVector()
            for j, (single, sctx) in enumerate(singles):
                want = single.EvalTimeDerivatives(sctx).CopyToVector()
                _compare(f"{stage}: time derivatives", got, want, j, k, rtol,
                         atol)
        bstates = _states(batch, bctx)
        for j, (single, sctx) in enumerate(singles):
            for kind, want in _states(single, sctx).items():
                _compare(f"{stage}: {kind} state", bstates[kind], want, j, k,
                         rtol, atol)
            if compare_extra is not None:
                compare_extra(batch, bctx, single, sctx, j)

    check("initial")
    if advance > 0.0:
        config = SimulatorConfig(integration_scheme="runge_kutta2",
                                 max_step_size=time_step,
                                 use_error_control=False)
        for system, context in [(batch, bctx), *singles]:
            sim = Simulator(system, context)
            ApplySimulatorConfig(config, sim)
            sim.AdvanceTo(advance)
        check(f"after {advance} s")


__all__ = ["assert_width_matches", "column", "stack"]
