"""A new controller is one new module: register it, and scenario files, `armdyn run` and sweeps
reach it by name.

    python examples/custom_controller.py

This one is PD with gravity compensation and a velocity feed-forward, on the bundled
joint-space scenario `joint-pd` (the file's `controller:` block is replaced by ours).
"""

from __future__ import annotations

from dataclasses import dataclass

from armdyn.control import register_controller
from armdyn.control._common import ControllerBase, config_from_mapping
from armdyn.experiments import load_scenario, run_scenario
from armdyn.trajectory.base import JointSample


@dataclass(frozen=True)
class DampedPDConfig:
    kp: float | list[float] = 50.0      # [N·m/rad], one number or one per joint
    kd: float | list[float] = 5.0       # [N·m·s/rad]
    saturate: bool = True


@register_controller("damped_pd", config=DampedPDConfig)
class DampedPD(ControllerBase):
    """τ = KP (q_d − q) + KD (q̇_d − q̇) + g(q)   (joint space)."""

    reference_type = JointSample

    def __init__(self, robot, config: DampedPDConfig | None = None, *, model=None) -> None:
        import numpy as np

        cfg = config or DampedPDConfig()
        super().__init__(robot, model, cfg.saturate, None)
        self.config = cfg
        self._kp = np.broadcast_to(np.asarray(cfg.kp, dtype=float), (self.dof,))
        self._kd = np.broadcast_to(np.asarray(cfg.kd, dtype=float), (self.dof,))

    @classmethod
    def from_options(cls, robot, options=None, *, model=None):
        return cls(robot, config_from_mapping(DampedPDConfig, options), model=model)

    def torques(self, t, q, qd, reference):
        e, ed = reference.q - q, reference.qd - qd
        tau = self._kp * e + self._kd * ed + self._robot.gravity_torques(q)
        return self._finish(t, tau, joint_error=e, joint_velocity_error=ed)


if __name__ == "__main__":
    scenario = load_scenario("joint-pd", {"controller": {
        "type": "damped_pd", "kp": [100, 100, 60, 60, 4, 4], "kd": [10, 10, 6, 6, 0.2, 0.2]}})
    result = run_scenario(scenario)
    s = result.summary()
    print(f"{s['controller']}: stable {s['stable']}, max position error "
          f"{s['max_position_error_mm']:.3f} mm")
