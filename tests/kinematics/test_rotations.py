"""Tests of armdyn.kinematics.rotations against finite differences, scipy and analytic facts."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation as ScipyRotation

from armdyn.kinematics import rotations as rot

SEQUENCES = rot.SUPPORTED_EULER_SEQUENCES
FAST = settings(max_examples=60, deadline=None)

angle = st.floats(-math.pi, math.pi, allow_nan=False)
unit_vec = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).filter(
    lambda v: np.linalg.norm(v) > 0.1
).map(lambda v: np.asarray(v) / np.linalg.norm(v))


def random_rotation(seed: int) -> np.ndarray:
    return ScipyRotation.random(random_state=seed).as_matrix()


def euler_on_branch(seq: str, a: float, b: float, c: float, margin: float = 0.05) -> np.ndarray:
    """Angles on the standard branch, at least ``margin`` away from singularities and wraps."""
    a = float(np.clip(a, -math.pi + margin, math.pi - margin))
    c = float(np.clip(c, -math.pi + margin, math.pi - margin))
    if seq == "ZYZ":
        b = float(np.interp(b, [-math.pi, math.pi], [margin, math.pi - margin]))
    else:
        b = float(np.interp(b, [-math.pi, math.pi], [-math.pi / 2 + margin, math.pi / 2 - margin]))
    return np.array([a, b, c])


def assert_rotation(R: np.ndarray) -> None:
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)


def omega_from_fd(R_of_t, t: float, h: float = 1e-6) -> np.ndarray:
    """Base-frame angular velocity from the central difference of R(t): S(ω) = Ṙ Rᵀ."""
    Rd = (R_of_t(t + h) - R_of_t(t - h)) / (2 * h)
    W = Rd @ R_of_t(t).T
    return np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2


# ------------------------------------------------------------------ elementary rotations


@FAST
@given(angle)
def test_elementary_rotations_match_rodrigues_and_scipy(a: float) -> None:
    for f, axis, name in ((rot.rot_x, [1, 0, 0], "x"), (rot.rot_y, [0, 1, 0], "y"), (rot.rot_z, [0, 0, 1], "z")):
        R = f(a)
        assert_rotation(R)
        np.testing.assert_allclose(R, rot.rotation_about_axis(axis, a), atol=1e-14)
        np.testing.assert_allclose(R, ScipyRotation.from_euler(name, a).as_matrix(), atol=1e-14)


def test_rot_z_quarter_turn_maps_x_to_y() -> None:
    np.testing.assert_allclose(rot.rot_z(math.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(rot.rot_x(math.pi / 2) @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(rot.rot_y(math.pi / 2) @ [0, 0, 1], [1, 0, 0], atol=1e-15)


@FAST
@given(st.lists(st.floats(-5, 5), min_size=3, max_size=3), st.lists(st.floats(-5, 5), min_size=3, max_size=3))
def test_skew_is_cross_product(v: list[float], w: list[float]) -> None:
    S = rot.skew(v)
    np.testing.assert_allclose(S, -S.T)
    np.testing.assert_allclose(S @ w, np.cross(v, w), atol=1e-12)
    np.testing.assert_allclose(rot.vee(S), v)


@FAST
@given(unit_vec, angle)
def test_rotation_about_axis_against_scipy(axis: np.ndarray, a: float) -> None:
    R = rot.rotation_about_axis(3.0 * axis, a)  # axis is normalised
    np.testing.assert_allclose(R, ScipyRotation.from_rotvec(a * axis).as_matrix(), atol=1e-13)
    np.testing.assert_allclose(R @ axis, axis, atol=1e-13)


def test_zero_axis_is_refused() -> None:
    with pytest.raises(ValueError, match="axis"):
        rot.rotation_about_axis([0, 0, 0], 1.0)


# ------------------------------------------------------------------ Euler angles


@pytest.mark.parametrize("seq", SEQUENCES)
@FAST
@given(a=angle, b=angle, c=angle)
def test_euler_to_rotation_against_scipy_intrinsic(seq: str, a: float, b: float, c: float) -> None:
    phi = np.array([a, b, c])
    R = rot.euler_to_rotation(phi, seq)
    assert_rotation(R)
    np.testing.assert_allclose(R, ScipyRotation.from_euler(seq, phi).as_matrix(), atol=1e-13)


def test_euler_sequences_are_the_stated_products() -> None:
    f, t, p = 0.3, -0.4, 1.2
    np.testing.assert_allclose(rot.euler_to_rotation([f, t, p], "ZYZ"), rot.rot_z(f) @ rot.rot_y(t) @ rot.rot_z(p))
    np.testing.assert_allclose(rot.euler_to_rotation([f, t, p], "XYZ"), rot.rot_x(f) @ rot.rot_y(t) @ rot.rot_z(p))
    np.testing.assert_allclose(rot.euler_to_rotation([f, t, p], "ZYX"), rot.rot_z(f) @ rot.rot_y(t) @ rot.rot_x(p))


@pytest.mark.parametrize("seq", SEQUENCES)
@FAST
@given(a=angle, b=angle, c=angle)
def test_euler_round_trip_angles_on_standard_branch(seq: str, a: float, b: float, c: float) -> None:
    phi = euler_on_branch(seq, a, b, c)
    np.testing.assert_allclose(rot.rotation_to_euler(rot.euler_to_rotation(phi, seq), seq), phi, atol=1e-9)


@pytest.mark.parametrize("seq", SEQUENCES)
@pytest.mark.parametrize("seed", range(25))
def test_euler_round_trip_rotation(seq: str, seed: int) -> None:
    R = random_rotation(seed)
    phi = rot.rotation_to_euler(R, seq)
    if seq == "ZYZ":
        assert 0.0 <= phi[1] <= math.pi
    else:
        assert -math.pi / 2 <= phi[1] <= math.pi / 2
    np.testing.assert_allclose(rot.euler_to_rotation(phi, seq), R, atol=1e-12)
    # scipy returns the same standard branch away from singularities
    np.testing.assert_allclose(phi, ScipyRotation.from_matrix(R).as_euler(seq), atol=1e-9)


@pytest.mark.parametrize(
    ("seq", "theta"), [("ZYZ", 0.0), ("ZYZ", math.pi), ("XYZ", math.pi / 2), ("XYZ", -math.pi / 2),
                       ("ZYX", math.pi / 2), ("ZYX", -math.pi / 2)]
)
def test_euler_at_singularity_reproduces_rotation_with_psi_zero(seq: str, theta: float) -> None:
    R = rot.euler_to_rotation([0.7, theta, -0.4], seq)
    phi = rot.rotation_to_euler(R, seq)
    assert phi[2] == 0.0
    assert phi[1] == pytest.approx(theta, abs=1e-7)
    np.testing.assert_allclose(rot.euler_to_rotation(phi, seq), R, atol=1e-12)


def test_unknown_sequence_lists_valid_ones() -> None:
    with pytest.raises(ValueError, match="ZYZ.*XYZ.*ZYX"):
        rot.euler_to_rotation([0, 0, 0], "XZX")
    with pytest.raises(ValueError, match="valid"):
        rot.euler_rate_matrix([0, 0, 0], "abc")


def test_thesis_eq_2_30_typo_is_corrected() -> None:
    # thesis eq. 2.30 prints T33 = cφ sθ for XYZ; at θ = 0 the third column must be e_z rotated
    # by Rx(φ), i.e. (0, −sin φ, cos φ), which needs T33 = cφ cθ.
    f = 0.5
    T = rot.euler_rate_matrix([f, 0.0, 0.0], "XYZ")
    np.testing.assert_allclose(T[:, 2], [0.0, -math.sin(f), math.cos(f)], atol=1e-15)


def _euler_path(seq: str, seed: int):
    rng = np.random.default_rng(seed)
    phi0 = euler_on_branch(seq, *rng.uniform(-math.pi, math.pi, 3), margin=0.2)
    w1, w2 = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3)

    def phi(t: float) -> np.ndarray:  # smooth non-polynomial Euler-angle path
        return phi0 + 0.3 * np.sin(w1 * t) + 0.2 * t * t * w2

    def phid(t: float) -> np.ndarray:
        return 0.3 * w1 * np.cos(w1 * t) + 0.4 * t * w2

    def phidd(t: float) -> np.ndarray:
        return -0.3 * w1 * w1 * np.sin(w1 * t) + 0.4 * w2

    return phi, phid, phidd


@pytest.mark.parametrize("seq", SEQUENCES)
@pytest.mark.parametrize("seed", range(10))
def test_euler_rate_matrix_against_finite_differences(seq: str, seed: int) -> None:
    phi, phid, _ = _euler_path(seq, seed)
    t = 0.37
    omega = rot.euler_rate_matrix(phi(t), seq) @ phid(t)
    omega_fd = omega_from_fd(lambda s: rot.euler_to_rotation(phi(s), seq), t)
    np.testing.assert_allclose(omega, omega_fd, atol=1e-8)


@pytest.mark.parametrize("seq", SEQUENCES)
@pytest.mark.parametrize("seed", range(10))
def test_euler_rate_matrix_dot_against_finite_differences(seq: str, seed: int) -> None:
    phi, phid, phidd = _euler_path(seq, seed)
    t, h = 0.37, 1e-6
    Td = rot.euler_rate_matrix_dot(phi(t), phid(t), seq)
    Td_fd = (rot.euler_rate_matrix(phi(t + h), seq) - rot.euler_rate_matrix(phi(t - h), seq)) / (2 * h)
    np.testing.assert_allclose(Td, Td_fd, atol=1e-8)
    # and the angular acceleration ω̇ = T φ̈ + Ṫ φ̇ against the difference of ω
    def omega(s: float) -> np.ndarray:
        return rot.euler_rate_matrix(phi(s), seq) @ phid(s)

    omegad = rot.euler_rate_matrix(phi(t), seq) @ phidd(t) + Td @ phid(t)
    np.testing.assert_allclose(omegad, (omega(t + h) - omega(t - h)) / (2 * h), atol=1e-7)


@pytest.mark.parametrize("seq", SEQUENCES)
def test_euler_rate_matrix_singular_exactly_at_gimbal_lock(seq: str) -> None:
    theta = 0.0 if seq == "ZYZ" else math.pi / 2
    assert abs(np.linalg.det(rot.euler_rate_matrix([0.3, theta, 0.2], seq))) < 1e-15
    theta = 1.0 if seq == "ZYZ" else 0.3
    assert abs(np.linalg.det(rot.euler_rate_matrix([0.3, theta, 0.2], seq))) > 0.1


# ------------------------------------------------------------------ quaternions


@pytest.mark.parametrize("seed", range(30))
def test_quaternion_against_scipy(seed: int) -> None:
    R = random_rotation(seed)
    q = rot.rotation_to_quaternion(R)
    assert q[0] >= 0.0
    assert np.linalg.norm(q) == pytest.approx(1.0)
    x, y, z, w = ScipyRotation.from_matrix(R).as_quat()  # scipy: scalar last
    q_sp = np.array([w, x, y, z]) * (1.0 if w >= 0 else -1.0)
    np.testing.assert_allclose(q, q_sp, atol=1e-12)
    np.testing.assert_allclose(rot.quaternion_to_rotation(q), R, atol=1e-12)


@FAST
@given(unit_vec, st.sampled_from([0.0, 1e-12, 1e-9, 1e-6, 1e-3, 0.5, 2.0, math.pi - 1e-3,
                                  math.pi - 1e-6, math.pi - 1e-9, math.pi]))
def test_axis_angle_and_quaternion_round_trips_near_0_and_pi(axis: np.ndarray, a: float) -> None:
    R = rot.axis_angle_to_rotation(axis, a)
    k, theta = rot.rotation_to_axis_angle(R)
    assert 0.0 <= theta <= math.pi
    assert theta == pytest.approx(a, abs=1e-9)
    np.testing.assert_allclose(rot.axis_angle_to_rotation(k, theta), R, atol=1e-12)
    if 1e-6 < a < math.pi - 1e-6:
        np.testing.assert_allclose(k, axis, atol=1e-9)
    q = rot.rotation_to_quaternion(R)
    np.testing.assert_allclose(rot.quaternion_to_rotation(q), R, atol=1e-12)
    w = rot.rotation_log(R)
    assert np.linalg.norm(w) == pytest.approx(a, abs=1e-9)
    np.testing.assert_allclose(rot.rotation_exp(w), R, atol=1e-12)
    if a < math.pi - 1e-6:  # exp/log are inverse on the open ball
        np.testing.assert_allclose(w, a * axis, atol=1e-9)


def test_small_angle_log_is_accurate_relative() -> None:
    axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    for a in (1e-14, 1e-10, 1e-7, 1e-5):
        w = rot.rotation_log(rot.rotation_exp(a * axis))
        np.testing.assert_allclose(w, a * axis, rtol=1e-6, atol=1e-18)


@FAST
@given(st.lists(st.floats(-4, 4), min_size=3, max_size=3))
def test_rotation_exp_against_scipy(w: list[float]) -> None:
    np.testing.assert_allclose(rot.rotation_exp(w), ScipyRotation.from_rotvec(w).as_matrix(), atol=1e-12)


@pytest.mark.parametrize("seed", range(15))
def test_quaternion_multiply_composes_rotations(seed: int) -> None:
    Ra, Rb = random_rotation(seed), random_rotation(seed + 100)
    qa, qb = rot.rotation_to_quaternion(Ra), rot.rotation_to_quaternion(Rb)
    np.testing.assert_allclose(rot.quaternion_to_rotation(rot.quaternion_multiply(qa, qb)), Ra @ Rb, atol=1e-12)
    np.testing.assert_allclose(rot.quaternion_to_rotation(rot.quaternion_conjugate(qa)), Ra.T, atol=1e-12)
    np.testing.assert_allclose(rot.quaternion_multiply(qa, rot.quaternion_conjugate(qa)), [1, 0, 0, 0], atol=1e-12)


@pytest.mark.parametrize("seed", range(10))
def test_slerp_endpoints_midpoint_and_constant_rate(seed: int) -> None:
    R0, R1 = random_rotation(seed), random_rotation(seed + 50)
    q0, q1 = rot.rotation_to_quaternion(R0), rot.rotation_to_quaternion(R1)
    np.testing.assert_allclose(rot.quaternion_to_rotation(rot.slerp(q0, q1, 0.0)), R0, atol=1e-12)
    np.testing.assert_allclose(rot.quaternion_to_rotation(rot.slerp(q0, q1, 1.0)), R1, atol=1e-12)
    total = rot.geodesic_angle(R0, R1)
    s = np.linspace(0, 1, 11)
    Rs = [rot.quaternion_to_rotation(rot.slerp(q0, q1, si)) for si in s]
    for si, Ri in zip(s, Rs):
        assert rot.geodesic_angle(R0, Ri) == pytest.approx(si * total, abs=1e-9)
        assert rot.geodesic_angle(Ri, R1) == pytest.approx((1 - si) * total, abs=1e-9)
    steps = [rot.geodesic_angle(a, b) for a, b in zip(Rs[:-1], Rs[1:])]
    np.testing.assert_allclose(steps, total / 10, atol=1e-9)
    # against scipy's Slerp at a few points
    from scipy.spatial.transform import Slerp

    ref = Slerp([0, 1], ScipyRotation.from_matrix(np.stack([R0, R1])))(s).as_matrix()
    np.testing.assert_allclose(np.stack(Rs), ref, atol=1e-10)


def test_slerp_takes_short_way_and_handles_identical() -> None:
    q0 = rot.rotation_to_quaternion(np.eye(3))
    q1 = -rot.rotation_to_quaternion(rot.rot_z(0.4))  # same rotation, opposite hemisphere
    R_half = rot.quaternion_to_rotation(rot.slerp(q0, q1, 0.5))
    np.testing.assert_allclose(R_half, rot.rot_z(0.2), atol=1e-12)
    np.testing.assert_allclose(rot.slerp(q0, q0, 0.3), q0)


# ------------------------------------------------------------------ errors, poses


@pytest.mark.parametrize("seed", range(15))
def test_orientation_errors(seed: int) -> None:
    Rd, R = random_rotation(seed), random_rotation(seed + 7)
    e_aa = rot.orientation_error_axis_angle(Rd, R)
    np.testing.assert_allclose(rot.rotation_exp(e_aa) @ R, Rd, atol=1e-12)  # base-frame error
    theta = np.linalg.norm(e_aa)
    assert theta == pytest.approx(rot.geodesic_angle(Rd, R), abs=1e-12)
    e_q = rot.orientation_error_quaternion(Rd, R)
    np.testing.assert_allclose(e_q, math.sin(theta / 2) * e_aa / theta, atol=1e-12)
    # and the literal formula of Siciliano eq. 3.91 with the signs chosen the same way
    qd, q = rot.rotation_to_quaternion(Rd), rot.rotation_to_quaternion(R)
    err = rot.quaternion_multiply(qd, rot.quaternion_conjugate(q))
    np.testing.assert_allclose(e_q, np.sign(err[0]) * err[1:], atol=1e-12)


def test_orientation_errors_vanish_and_are_small_rotations() -> None:
    R = random_rotation(3)
    np.testing.assert_allclose(rot.orientation_error_axis_angle(R, R), 0.0, atol=1e-14)
    np.testing.assert_allclose(rot.orientation_error_quaternion(R, R), 0.0, atol=1e-14)
    dw = np.array([1e-4, -2e-4, 3e-4])
    Rd = rot.rotation_exp(dw) @ R  # desired = small base-frame rotation of the current
    np.testing.assert_allclose(rot.orientation_error_axis_angle(Rd, R), dw, atol=1e-15)
    np.testing.assert_allclose(rot.orientation_error_quaternion(Rd, R), dw / 2, rtol=1e-7)


@pytest.mark.parametrize("a", [0.0, 1e-9, 1e-4, 1.0, math.pi - 1e-6, math.pi])
def test_geodesic_angle(a: float) -> None:
    R = random_rotation(11)
    Rb = R @ rot.rotation_about_axis([0.2, 0.3, -1.0], a)
    assert rot.geodesic_angle(R, Rb) == pytest.approx(a, abs=1e-9)
    assert rot.geodesic_angle(Rb, R) == pytest.approx(a, abs=1e-9)


@pytest.mark.parametrize("seq", SEQUENCES)
def test_pose_vector_round_trip(seq: str) -> None:
    R, p = random_rotation(5), np.array([0.1, -0.2, 0.3])
    T = rot.homogeneous(R, p)
    np.testing.assert_allclose(T[3], [0, 0, 0, 1])
    x = rot.pose_vector(T, seq)
    np.testing.assert_allclose(x[:3], p)
    np.testing.assert_allclose(rot.pose_from_vector(x, seq), T, atol=1e-12)


def test_bad_inputs_name_the_argument() -> None:
    with pytest.raises(ValueError, match="phi"):
        rot.euler_to_rotation([0.0, float("nan"), 0.0])
    with pytest.raises(ValueError, match="R"):
        rot.rotation_to_quaternion(np.eye(4))
    with pytest.raises(ValueError, match="q"):
        rot.quaternion_to_rotation([0, 0, 0, 0])
    with pytest.raises(ValueError, match="angle"):
        rot.rot_x(float("inf"))


def test_lower_case_sequences_are_refused() -> None:
    # scipy's lower case means extrinsic axes; refusing it avoids a silent convention mix-up
    with pytest.raises(ValueError, match="upper case"):
        rot.euler_to_rotation([0.1, 0.2, 0.3], "zyz")


def test_slerp_of_nearby_quaternions_is_accurate() -> None:
    R0 = random_rotation(21)
    for a in (1e-13, 1e-9, 1e-6):
        R1 = R0 @ rot.rotation_about_axis([0.3, -1.0, 0.2], a)
        q = rot.slerp(rot.rotation_to_quaternion(R0), rot.rotation_to_quaternion(R1), 0.25)
        assert rot.geodesic_angle(R0, rot.quaternion_to_rotation(q)) == pytest.approx(0.25 * a, rel=1e-4, abs=1e-15)


def _singular_rotations(seq: str) -> list[np.ndarray]:
    """Exactly singular rotations of ``seq`` (first and third axes aligned), built from the
    elementary rotations so that the gimbal entries are exact zeros or rounding-level."""
    out = []
    for a, c in ((0.3, -1.1), (2.9, 0.4), (-math.pi, 0.0), (0.0, 0.0)):
        if seq == "ZYZ":
            out += [rot.rot_z(a) @ rot.rot_z(c), rot.rot_z(a) @ rot.rot_y(math.pi) @ rot.rot_z(c)]
        else:
            first = rot.rot_x if seq == "XYZ" else rot.rot_z
            last = rot.rot_z if seq == "XYZ" else rot.rot_x
            for b in (math.pi / 2, -math.pi / 2):
                out.append(first(a) @ rot.rot_y(b) @ last(c))
    return out


@pytest.mark.parametrize("seq", SEQUENCES)
def test_rotation_to_euler_many_equals_the_loop(seq: str) -> None:
    Rs = np.concatenate([ScipyRotation.random(200, random_state=7).as_matrix(),
                         np.asarray(_singular_rotations(seq)), np.eye(3)[None]])
    batch = rot.rotation_to_euler_many(Rs, seq)
    loop = np.array([rot.rotation_to_euler(R, seq) for R in Rs])
    assert batch.shape == (Rs.shape[0], 3)
    np.testing.assert_allclose(batch, loop, rtol=0.0, atol=1e-12)
    back = rot.euler_to_rotation_many(batch, seq)
    np.testing.assert_allclose(back, Rs, rtol=0.0, atol=1e-12)
    assert rot.rotation_to_euler_many(np.empty((0, 3, 3)), seq).shape == (0, 3)


@pytest.mark.parametrize("seq", SEQUENCES)
def test_batched_euler_helpers_equal_the_scalar_ones(seq: str) -> None:
    rng = np.random.default_rng(3)
    phi = rng.uniform(-math.pi, math.pi, (50, 3))
    phid = rng.normal(size=(50, 3))
    np.testing.assert_allclose(rot.euler_to_rotation_many(phi, seq),
                               [rot.euler_to_rotation(p, seq) for p in phi], rtol=0.0, atol=1e-14)
    np.testing.assert_allclose(rot.euler_rate_matrix_many(phi, seq),
                               [rot.euler_rate_matrix(p, seq) for p in phi], rtol=0.0, atol=1e-14)
    np.testing.assert_allclose(rot.euler_rate_matrix_dot_many(phi, phid, seq),
                               [rot.euler_rate_matrix_dot(p, d, seq) for p, d in zip(phi, phid)],
                               rtol=0.0, atol=1e-14)


def test_rotation_exp_many_equals_the_loop() -> None:
    rng = np.random.default_rng(5)
    w = np.concatenate([rng.normal(size=(40, 3)), 1e-8 * rng.normal(size=(5, 3)), np.zeros((1, 3)),
                        (math.pi - 1e-9) * np.array([[0.0, 0.6, 0.8]])])
    np.testing.assert_allclose(rot.rotation_exp_many(w), [rot.rotation_exp(x) for x in w],
                               rtol=0.0, atol=1e-14)


@pytest.mark.parametrize("seq", SEQUENCES)
def test_rotation_to_euler_many_is_the_loop_bit_for_bit_wherever_r_lies(seq: str) -> None:
    """The same angles, to the last bit, for the same rotations at any address: metrics
    computed from a log are then the same in every process (numpy's vectorised arctan2 gave
    some rows other last bits by the array's 64-byte alignment)."""
    Rs = np.concatenate([ScipyRotation.random(500, random_state=11).as_matrix(),
                         np.asarray(_singular_rotations(seq))])
    loop = np.array([rot.rotation_to_euler(R, seq) for R in Rs])
    for offset in range(0, 64, 8):
        raw = np.empty(Rs.size * 8 + 64, dtype=np.uint8)
        at = raw[offset:offset + Rs.size * 8].view(np.float64).reshape(Rs.shape)
        at[:] = Rs
        np.testing.assert_array_equal(rot.rotation_to_euler_many(at, seq), loop,
                                      err_msg=f"R at offset {offset} B")


def test_rotation_to_euler_many_checks_its_input() -> None:
    with pytest.raises(ValueError, match="R"):
        rot.rotation_to_euler_many(np.eye(3), "ZYZ")
    with pytest.raises(ValueError, match="NaN"):
        rot.rotation_to_euler_many(np.full((2, 3, 3), np.nan), "ZYZ")
    with pytest.raises(ValueError, match="upper case"):
        rot.rotation_to_euler_many(np.eye(3)[None], "zyz")
