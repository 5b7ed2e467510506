import pytest

from armdyn.errors import ScenarioError
from armdyn.sim import PlantSpec, SimSettings


def test_defaults_and_derived():
    s = SimSettings(duration_s=2.0)
    assert s.dt == pytest.approx(1e-3)
    assert s.steps_per_tick == 4
    assert s.n_steps == 2000


def test_rate_ratio_must_be_whole():
    with pytest.raises(ValueError, match="control_rate_hz"):
        SimSettings(duration_s=1.0, physics_rate_hz=1000.0, control_rate_hz=300.0)
    with pytest.raises(ScenarioError, match="control_rate_hz"):
        SimSettings(duration_s=1.0, physics_rate_hz=1000.0, control_rate_hz=2000.0)
    assert SimSettings(duration_s=1.0, control_rate_hz=50.0).steps_per_tick == 20


@pytest.mark.parametrize("field,value", [
    ("duration_s", 0.0), ("duration_s", float("nan")), ("integrator", "euler"),
    ("delay_s", -0.1), ("jitter_s", float("inf")), ("encoder_counts_per_motor_turn", 0),
    ("encoder_counts_per_motor_turn", 10.5), ("velocity_from", "estimated"), ("seed", -1),
    ("max_position_error_m", 0.0), ("saturate", "yes"), ("initial_torque", "hold"),
])
def test_bad_settings_name_the_field(field, value):
    kwargs = {"duration_s": 1.0, field: value}
    with pytest.raises(ScenarioError, match=field):
        SimSettings(**kwargs)


@pytest.mark.parametrize("field,value", [
    ("payload_kg", -1.0), ("payload_com_m", (0.0, 0.0)), ("friction", "dry"),
    ("viscous", (0.1, -0.1)), ("mass_scale", 0.0), ("payload_schedule", ((2.0, 1.0),)),
    ("stick_velocity", 0.0),
])
def test_bad_plant_names_the_field(field, value):
    with pytest.raises(ScenarioError, match=field):
        PlantSpec(**{field: value})


def test_round_trip_dicts():
    s = SimSettings(duration_s=1.5, delay_s=0.004, encoder_counts_per_motor_turn=1024)
    assert SimSettings.from_dict(s.to_dict()) == s
    p = PlantSpec(payload_kg=2.0, payload_schedule=((0.5, 1.0),), viscous=(0.1,) * 6)
    assert PlantSpec.from_dict(p.to_dict()) == p
    with pytest.raises(ScenarioError, match="unknown"):
        SimSettings.from_dict({"duration_s": 1.0, "rate": 3})


def test_payload_attached():
    p = PlantSpec(payload_kg=1.0, payload_schedule=((1.0, 2.0),))
    assert not p.payload_attached(0.5) and p.payload_attached(1.0) and not p.payload_attached(2.0)
    assert not PlantSpec().payload_attached(0.0)
    assert PlantSpec(payload_kg=1.0).payload_attached(10.0)
