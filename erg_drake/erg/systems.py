"""The trajectory-based ERG as a Drake LeafSystem: reads ports, calls `GovernorCore`, holds
q_v and the diagnostics in Drake state (erg_drake.erg.core holds the update and its argument).
"""

from __future__ import annotations

import time
import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem
from erg_drake.obstacles.geometry import ObstacleSet
from erg_drake.erg.core import GOVERNOR_DIAGNOSTICS, GovernorCore


class ErgGovernor(LeafSystem):
    """Trajectory-based ERG: filters q_target into an applied reference q_applied = q_v.

    .. pydrake_system::

        name: ErgGovernor
        input_ports:
        - state
        - q_target
        - obstacles
        output_ports:
        - q_applied
        - diagnostics

    `state` is the measured [q; q̇]; `q_target` the desired q_r; `obstacles` an abstract
    ObstacleSet, held constant over one prediction. q_v and the diagnostics (named by
    GOVERNOR_DIAGNOSTICS: Δ, each κΔ term, the NF term norms, the predicted V(T) [J], the
    step, guard halvings, count of non-finite inputs, compute time [s]) are discrete state, updated every period and
    initialised to the measured q at initialization. Non-finite inputs hold q_v.
    """

    def __init__(self, *, core: GovernorCore):
        super().__init__()
        self._core = core
        n = core.params.navigation.q_min.size
        self._n = n
        self._state_port = self.DeclareVectorInputPort(name="state", size=2 * n)
        self._target_port = self.DeclareVectorInputPort(name="q_target", size=n)
        self._obstacles_port = self.DeclareAbstractInputPort(
            name="obstacles", model_value=AbstractValue.Make(ObstacleSet.empty()))
        size = n + len(GOVERNOR_DIAGNOSTICS)
        self._state_index = self.DeclareDiscreteState(size)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=core.params.period, offset_sec=0.0, update=self._update)
        self.DeclareInitializationDiscreteUpdateEvent(update=self._initialize)
        self.DeclareVectorOutputPort(
            name="q_applied", size=n, calc=self._calc_q_applied,
            prerequisites_of_calc={self.discrete_state_ticket(self._state_index)})
        self.DeclareVectorOutputPort(
            name="diagnostics", size=len(GOVERNOR_DIAGNOSTICS), calc=self._calc_diagnostics,
            prerequisites_of_calc={self.discrete_state_ticket(self._state_index)})

    @property
    def core(self) -> GovernorCore:
        return self._core

    def get_state_input_port(self):
        return self._state_port

    def get_q_target_input_port(self):
        return self._target_port

    def get_obstacles_input_port(self):
        return self._obstacles_port

    def _initialize(self, context, discrete_state):
        x = self._state_port.Eval(context)
        values = np.zeros(self._n + len(GOVERNOR_DIAGNOSTICS))
        values[: self._n] = x[: self._n]
        discrete_state.set_value(self._state_index, values)

    def _update(self, context, discrete_state):
        start = time.perf_counter()
        n = self._n
        held = context.get_discrete_state(self._state_index).get_value()
        q_v = held[:n].copy()
        count = held[n + GOVERNOR_DIAGNOSTICS.index("nonfinite_inputs")]
        x = self._state_port.Eval(context)
        q_r = self._target_port.Eval(context)
        obstacles = self._obstacles_port.Eval(context)
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(q_r)) and obstacles.is_finite()):
            diagnostics = np.zeros(len(GOVERNOR_DIAGNOSTICS))
            diagnostics[GOVERNOR_DIAGNOSTICS.index("nonfinite_inputs")] = count + 1
            result = np.concatenate([q_v, diagnostics])
        else:
            step = self._core.update(x[:n], x[n:], q_v, q_r, obstacles)
            step.diagnostics[GOVERNOR_DIAGNOSTICS.index("nonfinite_inputs")] = count
            result = np.concatenate([step.q_v, step.diagnostics])
        result[-1] = time.perf_counter() - start
        discrete_state.set_value(self._state_index, result)

    def _calc_q_applied(self, context, output: BasicVector):
        output.SetFromVector(context.get_discrete_state(self._state_index).get_value()[: self._n])

    def _calc_diagnostics(self, context, output: BasicVector):
        output.SetFromVector(context.get_discrete_state(self._state_index).get_value()[self._n:])
