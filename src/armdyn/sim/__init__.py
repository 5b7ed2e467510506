"""Closed-loop simulation (thesis §5, and what its conclusion asks for): a plant with what the
controller does not know (payload, model errors, friction, armature), integrated at the physics
rate, a controller at its own rate with zero-order hold, latency, jitter, encoder quantisation,
noise, saturation and joint limits; a builtin backend and a MuJoCo one.

    from armdyn.sim import SimSettings, PlantSpec, simulate
    log = simulate(robot, controller, trajectory, SimSettings(duration_s=5.0), q0=q0)
    log.stable, log.reason, log.position, log.position_ref

Modules: :mod:`~armdyn.sim.settings` (SimSettings, PlantSpec), :mod:`~armdyn.sim.loop`
(simulate), :mod:`~armdyn.sim.log` (SimLog), :mod:`~armdyn.sim.plant`,
:mod:`~armdyn.sim.integrators`, :mod:`~armdyn.sim.sensors`, :mod:`~armdyn.sim.divergence`,
:mod:`~armdyn.sim.backends` (builtin, mujoco).
"""

from armdyn.sim.log import SimLog
from armdyn.sim.loop import simulate
from armdyn.sim.settings import PlantSpec, SimSettings

__all__ = ["PlantSpec", "SimLog", "SimSettings", "simulate"]
