"""The trajectory-based ERG as a Drake LeafSystem: reads ports, calls `GovernorCore`, keeps
q_v, the diagnostics and the update's compute time in Drake state (the update law and its
argument are in erg_drake.erg.core).
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from erg_drake.erg.core import GOVERNOR_DIAGNOSTICS, GovernorCore
from erg_drake.obstacles.geometry import ObstacleSet

_NONFINITE = GOVERNOR_DIAGNOSTICS.index("nonfinite_inputs")
_DIAG_BRAKING = GOVERNOR_DIAGNOSTICS.index("braking")


class ErgGovernor(LeafSystem):
    """Trajectory-based ERG: filters q_target into an applied reference q_applied = q_v.

    .. pydrake_system::

        name: ErgGovernor
        input_ports:
        - state
        - q_target
        - obstacles
        - state_age (optional)
        - state_time (optional)
        - q_in_force (optional)
        output_ports:
        - q_applied
        - diagnostics
        - compute_time

    `state` is the measured [q; q̇]; `q_target` the desired q_r; `obstacles` an abstract
    ObstacleSet, held constant over one prediction. Discrete state groups, updated every
    period: q_v (initialised to the measured q at initialization), the diagnostics (named
    by GOVERNOR_DIAGNOSTICS) and the wall-clock time of the last update [s], each the output
    of the same name, `braking` (the ticks braking has been executed for, 0 when not:
    until the arm is at rest, erg_drake.erg.failsafe, or past the failsafe's horizon a
    verified hold) and `expected`, [q0; q̇0; t0] the state the accepted failsafe
    was verified from and when (GovernorCore.update: a state outside the envelope of what
    it predicts for the next measurement brakes, or holds q_v). With `state_age` (a robot
    heard over LCM), the input of that name [s] says how old `state` is and `state_time`
    [s] when it was measured (the status's utime; without them, the context's time); with
    `state_age_offset` [s] (the command's way to the robot) added, the update first
    advances the state by that much. `q_in_force` (with state_age) is the q the robot
    executes — the last command that left (CommandOutbox.last_sent) — from which the update
    steps instead of its own q_v once finite: a command withheld or clipped at the seam is
    not in force, and a q_v verified from another one would not be.
    Non-finite inputs are counted; with a finite state but a non-finite reference or
    obstacle set (data older than the sensing's max age), the governor continues the
    failsafe it verified last (`GovernorCore.blind_braking_step`: braking to rest, or
    holding q_v with a holding failsafe) instead of stepping. A non-finite state (or age)
    holds q_v (PD+g then outputs τ = 0); without a state at initialization q_v starts as
    NaN and is set to the first finite q measured.
    """

    def __init__(self, *, core: GovernorCore, state_age: bool = False,
                 state_age_offset: float = 0.0):
        super().__init__()
        self._core = core
        n = core.params.navigation.q_min.size
        self._n = n
        self._state_port = self.DeclareVectorInputPort(name="state", size=2 * n)
        self._age_port = (self.DeclareVectorInputPort(name="state_age", size=1) if state_age
                          else None)
        self._time_port = (self.DeclareVectorInputPort(name="state_time", size=1) if state_age
                           else None)
        self._in_force_port = (self.DeclareVectorInputPort(name="q_in_force", size=n)
                               if state_age else None)
        self._age_offset = float(state_age_offset)
        self._target_port = self.DeclareVectorInputPort(name="q_target", size=n)
        self._obstacles_port = self.DeclareAbstractInputPort(
            name="obstacles", model_value=AbstractValue.Make(ObstacleSet.empty()))
        self._q_v_index = self.DeclareDiscreteState(n)
        self._diagnostics_index = self.DeclareDiscreteState(len(GOVERNOR_DIAGNOSTICS))
        self._compute_time_index = self.DeclareDiscreteState(1)
        self._braking_index = self.DeclareDiscreteState(1)
        self._expected_index = self.DeclareDiscreteState(np.full(2 * n + 1, np.nan))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=core.params.period, offset_sec=0.0, update=self._update)
        self.DeclareInitializationDiscreteUpdateEvent(update=self._initialize)
        self.DeclareStateOutputPort("q_applied", self._q_v_index)
        self.DeclareStateOutputPort("diagnostics", self._diagnostics_index)
        self.DeclareStateOutputPort("compute_time", self._compute_time_index)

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
        discrete_state.set_value(self._q_v_index, x[: self._n])
        # One update from the initial state, its result dropped: it loads the compiled
        # kernels the first tick would (a cold cache compiles them) before the run's clock.
        q_r, obstacles = self._target_port.Eval(context), self._obstacles_port.Eval(context)
        if np.all(np.isfinite(x)) and np.all(np.isfinite(q_r)) and obstacles.is_finite():
            # Every path a live tick takes: an aged state, an expectation to compare with.
            age = 0.0 if self._age_port is None else self._age_offset + 1e-3
            self._core.update(x[: self._n], x[self._n:], x[: self._n], q_r, obstacles,
                              state_age=age, expected=np.concatenate([x, [0.0]]),
                              state_time=1e-3)

    def _update(self, context, discrete_state):
        start = time.perf_counter()
        n = self._n
        q_v = context.get_discrete_state(self._q_v_index).get_value()
        count = context.get_discrete_state(self._diagnostics_index).get_value()[_NONFINITE]
        x = self._state_port.Eval(context)
        q_r = self._target_port.Eval(context)
        obstacles = self._obstacles_port.Eval(context)
        braking_ticks = int(context.get_discrete_state(self._braking_index).get_value()[0])
        braking = braking_ticks > 0
        expected = context.get_discrete_state(self._expected_index).get_value()
        age = (0.0 if self._age_port is None
               else float(self._age_port.Eval(context)[0]) + self._age_offset)
        measured = (context.get_time() if self._time_port is None
                    else float(self._time_port.Eval(context)[0]))
        if self._in_force_port is not None:
            in_force = self._in_force_port.Eval(context)
            if np.all(np.isfinite(in_force)):
                q_v = in_force.copy()
        if not np.all(np.isfinite(q_v)) and np.all(np.isfinite(x)):
            # No state at initialization (a robot heard over LCM): start from the first one.
            q_v = x[:n].copy()
        if not np.all(np.isfinite(q_v)):
            diagnostics = np.zeros(len(GOVERNOR_DIAGNOSTICS))
            diagnostics[_NONFINITE] = count + 1
            discrete_state.set_value(self._diagnostics_index, diagnostics)
            discrete_state.set_value(self._compute_time_index, [time.perf_counter() - start])
            return
        expected_next = np.full(2 * n + 1, np.nan)
        if (np.all(np.isfinite(x)) and np.all(np.isfinite(q_r)) and obstacles.is_finite()
                and np.isfinite(age)):
            step = self._core.update(x[:n], x[n:], q_v, q_r, obstacles, braking=braking,
                                     braking_ticks=braking_ticks, state_age=age,
                                     expected=expected,
                                     state_time=measured if np.isfinite(measured) else None)
            q_v, diagnostics, braking = step.q_v, step.diagnostics, step.braking
            expected_next = step.expected
            diagnostics[_NONFINITE] = count
        else:
            diagnostics = np.zeros(len(GOVERNOR_DIAGNOSTICS))
            diagnostics[_NONFINITE] = count + 1
            if np.all(np.isfinite(x)):  # no trustworthy reference or obstacles: brake to rest
                q_v, braking = self._core.blind_braking_step(x[:n], x[n:], q_v)
                diagnostics[_DIAG_BRAKING] = float(braking)
        discrete_state.set_value(self._q_v_index, q_v)
        discrete_state.set_value(self._diagnostics_index, diagnostics)
        discrete_state.set_value(self._braking_index,
                                 [float(braking_ticks + 1) if braking else 0.0])
        discrete_state.set_value(self._expected_index, expected_next)
        discrete_state.set_value(self._compute_time_index, [time.perf_counter() - start])
