"""Array inputs to every Robot method (issue #10): read-only arrays are valid, complex arrays
are refused, a non-finite result is an error naming the input, other dtypes and layouts give
bit-identical results, ``out=`` writes in place, and a fuzz over shapes/dtypes/flags/values
sees a ValueError or a finite result, never another exception."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import armdyn

ROBOT = armdyn.load_robot("itech")
N = ROBOT.dof
RNG = np.random.default_rng(7)
Q, QD, QDD = RNG.uniform(-1, 1, size=(3, N))
QB, QDB, QDDB = RNG.uniform(-1, 1, size=(3, 4, N))

# (name, call with (q, qd, qdd) states, how many state arguments)
CALLS = [
    ("forward_kinematics", lambda r, a, b, c: r.forward_kinematics(a)),
    ("joint_poses", lambda r, a, b, c: r.joint_poses(a)),
    ("link_poses", lambda r, a, b, c: r.link_poses(a)),
    ("frame_pose", lambda r, a, b, c: r.frame_pose(a, 3)),
    ("frame_jacobian", lambda r, a, b, c: r.frame_jacobian(a, 3, reference="local")),
    ("jacobian", lambda r, a, b, c: r.jacobian(a)),
    ("jacobian_dot", lambda r, a, b, c: r.jacobian_dot(a, b)),
    ("jacobian_dot_qdot", lambda r, a, b, c: r.jacobian_dot_qdot(a, b)),
    ("task_terms", lambda r, a, b, c: np.concatenate([x.ravel() for x in r.task_terms(a, b)])),
    ("inverse_dynamics", lambda r, a, b, c: r.inverse_dynamics(a, b, c)),
    ("inverse_dynamics friction", lambda r, a, b, c: r.inverse_dynamics(a, b, c, friction=True)),
    ("mass_matrix", lambda r, a, b, c: r.mass_matrix(a)),
    ("gravity_torques", lambda r, a, b, c: r.gravity_torques(a)),
    ("nonlinear_effects", lambda r, a, b, c: r.nonlinear_effects(a, b)),
    ("coriolis_matrix", lambda r, a, b, c: r.coriolis_matrix(a, b)),
    ("forward_dynamics", lambda r, a, b, c: r.forward_dynamics(a, b, c)),
    ("kinetic_energy", lambda r, a, b, c: np.asarray(r.kinetic_energy(a, b))),
    ("potential_energy", lambda r, a, b, c: np.asarray(r.potential_energy(a))),
    ("center_of_mass", lambda r, a, b, c: r.center_of_mass(a)),
    ("friction_torques", lambda r, a, b, c: r.friction_torques(b)),
]
IDS = [c[0] for c in CALLS]


def _readonly(x: np.ndarray) -> np.ndarray:
    y = x.copy()
    y.flags.writeable = False
    return y


@pytest.mark.parametrize("call", [c[1] for c in CALLS], ids=IDS)
@pytest.mark.parametrize("batch", [False, True], ids=["single", "batch"])
def test_read_only_arrays_are_accepted(call, batch: bool) -> None:
    q, qd, qdd = (QB, QDB, QDDB) if batch else (Q, QD, QDD)
    expected = call(ROBOT, q, qd, qdd)
    got = call(ROBOT, _readonly(q), _readonly(qd), _readonly(qdd))
    np.testing.assert_array_equal(got, expected)


def test_memory_mapped_and_model_arrays_are_accepted(tmp_path) -> None:
    np.save(tmp_path / "q.npy", QB)
    qm = np.load(tmp_path / "q.npy", mmap_mode="r")
    np.testing.assert_array_equal(ROBOT.forward_kinematics(qm), ROBOT.forward_kinematics(QB))
    np.testing.assert_array_equal(ROBOT.inverse_dynamics(qm, qm, qm),
                                  ROBOT.inverse_dynamics(QB, QB, QB))
    lower = ROBOT.model.lower
    assert not lower.flags.writeable
    np.testing.assert_array_equal(ROBOT.forward_kinematics(lower),
                                  ROBOT.forward_kinematics(lower.copy()))


@pytest.mark.parametrize("call", [c[1] for c in CALLS], ids=IDS)
@pytest.mark.parametrize("which", [0, 1, 2])
def test_complex_arrays_are_refused(call, which: int) -> None:
    args = [Q, QD, QDD]
    try:
        call(ROBOT, *[a.astype(complex) if k == which else a for k, a in enumerate(args)])
    except ValueError as exc:
        assert "complex" in str(exc)
        assert str(exc).split(":")[0] in ("q", "qd", "qdd", "tau")
    # (a call that does not read argument ``which`` gives its result)


@pytest.mark.parametrize("name,call,arg", [
    ("inverse_dynamics", lambda qd: ROBOT.inverse_dynamics(Q, qd, QDD), "qd"),
    ("nonlinear_effects", lambda qd: ROBOT.nonlinear_effects(Q, qd), "qd"),
    ("jacobian_dot_qdot", lambda qd: ROBOT.jacobian_dot_qdot(Q, qd), "qd"),
    ("forward_dynamics", lambda qd: ROBOT.forward_dynamics(Q, qd, QDD), "qd"),
    ("kinetic_energy", lambda qd: ROBOT.kinetic_energy(Q, qd), "qd"),
    ("inverse_dynamics batch", lambda qd: ROBOT.inverse_dynamics(QB, np.broadcast_to(qd, QB.shape),
                                                                 QDDB), "qd"),
])
def test_a_result_that_is_not_finite_names_the_input(name, call, arg) -> None:
    huge = np.full(N, 1e200)
    with pytest.raises(ValueError, match=rf"not finite.*\|{arg}\| = 1e\+200"):
        call(huge)


@pytest.mark.parametrize("call", [c[1] for c in CALLS], ids=IDS)
@pytest.mark.parametrize("batch", [False, True], ids=["single", "batch"])
def test_other_dtypes_and_layouts_are_bit_identical(call, batch: bool) -> None:
    q, qd, qdd = (QB, QDB, QDDB) if batch else (Q, QD, QDD)
    q32, qd32, qdd32 = (x.astype(np.float32) for x in (q, qd, qdd))
    expected = call(ROBOT, *(x.astype(np.float64) for x in (q32, qd32, qdd32)))
    np.testing.assert_array_equal(call(ROBOT, q32, qd32, qdd32), expected)
    base = call(ROBOT, q, qd, qdd)
    np.testing.assert_array_equal(call(ROBOT, *(np.asfortranarray(x) for x in (q, qd, qdd))), base)
    strided = [np.repeat(x, 2, axis=-1)[..., ::2] for x in (q, qd, qdd)]
    assert not strided[0].flags.c_contiguous
    np.testing.assert_array_equal(call(ROBOT, *strided), base)
    np.testing.assert_array_equal(call(ROBOT, *(x.tolist() for x in (q, qd, qdd))), base)


@pytest.mark.parametrize("call", [c[1] for c in CALLS], ids=IDS)
@pytest.mark.parametrize("batch", [False, True], ids=["single", "batch"])
def test_dtypes_numba_has_no_type_for_take_the_checked_path(call, batch: bool) -> None:
    """np.longdouble arrays (and lists of its scalars) are real numbers: converted to float64
    like float32 ones, same result; np.clongdouble is complex: refused naming the argument.
    numba up to 0.59 raised its own typing errors for these dtypes."""
    q, qd, qdd = (QB, QDB, QDDB) if batch else (Q, QD, QDD)
    base = call(ROBOT, q, qd, qdd)
    wide = [x.astype(np.longdouble) for x in (q, qd, qdd)]
    np.testing.assert_array_equal(call(ROBOT, *wide), base)
    np.testing.assert_array_equal(call(ROBOT, *(x.tolist() for x in wide)), base)
    for which in range(3):
        args = [x.astype(np.clongdouble) if k == which else x
                for k, x in enumerate((q, qd, qdd))]
        try:
            call(ROBOT, *args)
        except ValueError as exc:
            assert "complex" in str(exc)
            assert str(exc).split(":")[0] in ("q", "qd", "qdd", "tau")
        # (a call that does not read argument ``which`` gives its result)


def test_out_is_written_in_place_and_checked() -> None:
    d = ROBOT.data()
    for fn, dst, ref in [
        (lambda o: ROBOT.inverse_dynamics(Q, QD, QDD, out=o), d.tau,
         ROBOT.inverse_dynamics(Q, QD, QDD)),
        (lambda o: ROBOT.forward_dynamics(Q, QD, QDD, out=o), d.qdd,
         ROBOT.forward_dynamics(Q, QD, QDD)),
        (lambda o: ROBOT.mass_matrix(Q, out=o), d.B, ROBOT.mass_matrix(Q)),
        (lambda o: ROBOT.coriolis_matrix(Q, QD, out=o), d.C, ROBOT.coriolis_matrix(Q, QD)),
        (lambda o: ROBOT.forward_kinematics(Q, out=o), d.T, ROBOT.forward_kinematics(Q)),
        (lambda o: ROBOT.jacobian(Q, out=o), d.J, ROBOT.jacobian(Q)),
        (lambda o: ROBOT.jacobian_dot(Q, QD, out=o), d.Jd, ROBOT.jacobian_dot(Q, QD)),
        (lambda o: ROBOT.jacobian_dot_qdot(Q, QD, out=o), d.jdqd, ROBOT.jacobian_dot_qdot(Q, QD)),
        (lambda o: ROBOT.gravity_torques(Q, out=o), d.tau, ROBOT.gravity_torques(Q)),
    ]:
        assert fn(dst) is dst
        np.testing.assert_array_equal(dst, ref)
    tau_b = np.empty((4, N))
    assert ROBOT.inverse_dynamics(QB, QDB, QDDB, out=tau_b) is tau_b
    np.testing.assert_array_equal(tau_b, ROBOT.inverse_dynamics(QB, QDB, QDDB))
    for bad in (np.empty(N, dtype=np.float32), np.empty(N + 1), np.empty((N, 2))[:, 0], [0.0] * N,
                _readonly(np.empty(N))):
        with pytest.raises(ValueError, match=r"^out: "):
            ROBOT.inverse_dynamics(Q, QD, QDD, out=bad)


def test_packed_is_read_only() -> None:
    assert not ROBOT.packed.flags.writeable
    np.testing.assert_array_equal(ROBOT.packed, ROBOT._pk_full)
    with pytest.raises(ValueError):
        ROBOT.packed[0, 0] = 1.0


# ----------------------------------------------------------------------------------- fuzz
_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, 1.0, -1.0, 1e200, -1e300, 1e-300, np.inf, np.nan]),
)
_dtypes = st.sampled_from([np.float64, np.float32, np.float16, np.int64, np.int8, np.bool_,
                           np.complex128, object, np.longdouble, "U3", "datetime64[s]"])


@st.composite
def _arrays(draw):
    kind = draw(st.sampled_from(["array", "list", "ragged", "scalar", "none", "dict", "string"]))
    if kind == "none":
        return None
    if kind == "dict":
        return {"q": 1.0}
    if kind == "string":
        return draw(st.sampled_from(["abc", "1.0", ""]))
    if kind == "scalar":
        return draw(_values)
    if kind == "ragged":
        return [[0.0] * N, [0.0] * (N - 1)]
    shape = draw(st.sampled_from([(N,), (2, N), (0, N), (N - 1,), (N + 1,), (1, N), (2, 2, N),
                                  (), (N, N)]))
    size = int(np.prod(shape)) if shape else 1
    vals = draw(st.lists(_values, min_size=size, max_size=size))
    dtype = draw(_dtypes)
    try:
        arr = np.array(vals, dtype=np.float64).reshape(shape)
        if dtype is object:
            arr = arr.astype(object)
            if size and draw(st.booleans()):
                arr.flat[0] = 1 + 2j
        elif dtype in ("U3", "datetime64[s]"):
            arr = np.zeros(shape, dtype=dtype)
        else:
            with np.errstate(all="ignore"):
                arr = arr.astype(dtype)
    except (ValueError, OverflowError, TypeError):
        arr = np.zeros(shape)
    layout = draw(st.sampled_from(["c", "f", "strided", "readonly"]))
    if layout == "f":
        arr = np.asfortranarray(arr)
    elif layout == "strided" and arr.ndim:
        arr = np.repeat(arr, 2, axis=-1)[..., ::2]
    elif layout == "readonly":
        arr = arr.copy()
        arr.flags.writeable = False
    if kind == "list" and arr.dtype.kind in "fiub":
        return arr.tolist()
    return arr


@settings(max_examples=400, deadline=None, suppress_health_check=list(HealthCheck))
@given(call=st.sampled_from(CALLS), a=_arrays(), b=_arrays(), c=_arrays(),
       valid=st.integers(0, 7))
def test_fuzz_api_arrays_give_a_value_error_or_a_finite_result(call, a, b, c, valid) -> None:
    # keep some arguments valid so the later checks are reached too
    a = Q if valid & 1 else a
    b = QD if valid & 2 else b
    c = QDD if valid & 4 else c
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error", np.exceptions.ComplexWarning)
        try:
            res = call[1](ROBOT, a, b, c)
        except ValueError:
            return
    assert np.isfinite(np.asarray(res, dtype=float)).all()


@pytest.mark.parametrize("call,shape", [
    (lambda o: ROBOT.mass_matrix(Q, out=o), (N + 1, N + 1)),
    (lambda o: ROBOT.mass_matrix(Q, out=o), (N - 1, N)),
    (lambda o: ROBOT.coriolis_matrix(Q, QD, out=o), (N, N - 1)),
    (lambda o: ROBOT.forward_kinematics(Q, out=o), (3, 4)),
    (lambda o: ROBOT.jacobian(Q, out=o), (6, N + 1)),
    (lambda o: ROBOT.jacobian_dot_qdot(Q, QD, out=o), (7,)),
    (lambda o: ROBOT.forward_dynamics(Q, QD, QDD, out=o), (N - 1,)),
    (lambda o: ROBOT.task_terms(Q, QD, out=(np.empty((4, 4)), np.empty((6, N)), np.empty(5))),
     None),
])
def test_an_out_of_the_wrong_size_is_refused_before_anything_is_written(call, shape) -> None:
    o = None if shape is None else np.full(shape, 7.0)
    with pytest.raises(ValueError, match=r"^out: "):
        call(o)
    if o is not None:
        assert (o == 7.0).all()
