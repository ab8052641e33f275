"""FK and Jacobians through the Python API against the independent reference vectors, finite
differences, and the per-call results (batches must equal them bit for bit)."""

import pickle

import numpy as np
import pytest

import poekin
from conftest import ROOT, reference, within_limits

TOL = 1e-12


def check_reference(robot, frame, file, pad=0):
    entries = reference(file)
    assert len(entries) >= 50
    for e in entries:
        q = np.concatenate([e["q"], np.zeros(pad)])
        n = len(e["q"])
        t = robot.fk(q, frame)
        np.testing.assert_allclose(t, e["T"], rtol=0, atol=TOL)
        js = robot.jacobian(q, frame, kind="space")
        jb = robot.jacobian(q, frame, kind="body")
        np.testing.assert_allclose(js[:, :n], e["J_space"], rtol=0, atol=TOL)
        np.testing.assert_allclose(jb[:, :n], e["J_body"], rtol=0, atol=TOL)
        assert np.all(js[:, n:] == 0.0), "a padded joint moves the frame"


def test_classic_tool_tip_generated_and_runtime(classic, classic_runtime):
    assert classic.engine() == "generated"
    assert classic_runtime.engine() == "poe"
    for robot in (classic, classic_runtime):
        check_reference(robot, "tool_tip", "dvrk_classic_public.json")


def test_wang_tool_matches_reference():
    psm = poekin.Robot.shipped("psm")
    assert psm.engine("tool") == "generated"
    check_reference(psm, "tool", "wang_tree_public.json", pad=1)


def test_specs_not_shipped_run_on_the_runtime_engine():
    seed = poekin.Robot.from_spec(ROOT / "tests" / "fixtures" / "seed_poe.toml")
    assert seed.engine() == "poe"
    check_reference(seed, "tool", "seed_poe_public.json")
    literal = poekin.Robot.from_spec(ROOT / "tests" / "fixtures" / "psm_classic_literal.toml")
    check_reference(literal, "tool_tip", "dvrk_classic_literal_public.json")


def test_a_spec_file_with_the_shipped_bytes_runs_generated():
    robot = poekin.Robot.from_spec(ROOT / "psm-spec" / "psm-classic.toml")
    assert robot.engine() == "generated"


@pytest.mark.parametrize("name", poekin.shipped_robots())
def test_every_shipped_robot_agrees_with_its_runtime_twin(name):
    shipped = poekin.Robot.shipped(name)
    twin = poekin.Robot.from_toml(shipped.spec + "\n# edited\n")
    assert twin.engine() == "poe"
    qs = within_limits(shipped, 50, 1)
    frame = shipped.default_frame
    batch = shipped.fk(qs, frame)
    np.testing.assert_allclose(batch, twin.fk(qs, frame), rtol=0, atol=TOL)
    for k in (0, 13, 49):  # batches (in SIMD lanes where that keeps the bits) = single calls
        assert np.array_equal(batch[k], shipped.fk(qs[k], frame))
    for kind in ("space", "body", "analytic"):
        jb = shipped.jacobian(qs, frame, kind=kind)
        np.testing.assert_allclose(jb, twin.jacobian(qs, frame, kind=kind), rtol=0, atol=TOL)
        tb, jb2 = shipped.fk_jacobian(qs, frame, kind=kind)
        assert np.array_equal(jb2, jb) and np.array_equal(tb, batch)
        for k in (0, 13, 49):
            assert np.array_equal(jb[k], shipped.jacobian(qs[k], frame, kind=kind))


def test_jacobians_are_derivatives_of_fk(classic_runtime):
    """Central differences of the FK: the analytic Jacobian is dp/dq; the space Jacobian's
    angular rows are the rotation's rate (dR R^T) and its linear rows v_s = pdot - w x p."""
    robot = classic_runtime
    h = 1e-6
    for q in within_limits(robot, 10, 2):
        t = robot.fk(q)
        js = robot.jacobian(q)
        ja = robot.jacobian(q, kind="analytic")
        for j in range(robot.dof):
            dq = np.zeros(robot.dof)
            dq[j] = h
            d = (robot.fk(q + dq) - robot.fk(q - dq)) / (2 * h)
            np.testing.assert_allclose(ja[:, j], d[:3, 3], atol=1e-8)
            w = d[:3, :3] @ t[:3, :3].T
            np.testing.assert_allclose(js[:3, j], [w[2, 1], w[0, 2], w[1, 0]], atol=1e-8)
            np.testing.assert_allclose(
                js[3:, j], d[:3, 3] - np.cross(js[:3, j], t[:3, 3]), atol=1e-8
            )


def test_order_v_omega_swaps_the_row_blocks(classic):
    q = within_limits(classic, 1, 3)[0]
    for kind in ("space", "body"):
        a = classic.jacobian(q, kind=kind)
        b = classic.jacobian(q, kind=kind, order="v_omega")
        assert np.array_equal(b[:3], a[3:]) and np.array_equal(b[3:], a[:3])


def test_batches_equal_per_call_bit_for_bit(classic, classic_runtime):
    for robot in (classic, classic_runtime):
        qs = within_limits(robot, 300, 4)
        for frame in robot.frames[:3]:
            ts = robot.fk(qs, frame)
            jb = robot.jacobian(qs, frame, kind="body", order="v_omega")
            tt, jj = robot.fk_jacobian(qs, frame, kind="body", order="v_omega")
            assert ts.shape == (300, 4, 4) and jb.shape == (300, 6, robot.dof)
            assert np.array_equal(tt, ts) and np.array_equal(jj, jb)
            for k in (0, 137, 299):
                assert np.array_equal(ts[k], robot.fk(qs[k], frame))
                assert np.array_equal(jb[k], robot.jacobian(qs[k], frame, kind="body", order="v_omega"))
        big = within_limits(robot, 20000, 5)
        one = robot.fk(big, threads=1)
        assert np.array_equal(robot.fk(big, threads=2), one)
        assert np.array_equal(robot.fk(big), one)


def test_out_arrays_are_filled_in_place(classic):
    qs = within_limits(classic, 10, 6)
    out = np.empty((10, 4, 4))
    r = classic.fk(qs, out=out)
    assert r is out and np.array_equal(out, classic.fk(qs))
    jout = np.empty((10, 3, 6))
    classic.jacobian(qs, kind="analytic", out=jout)
    assert np.array_equal(jout, classic.jacobian(qs, kind="analytic"))
    with pytest.raises(ValueError, match=r"out: expected shape \(10, 4, 4\)"):
        classic.fk(qs, out=np.empty((9, 4, 4)))
    with pytest.raises(TypeError, match="out: expected a float64"):
        classic.fk(qs, out=np.empty((10, 4, 4), dtype=np.float32))
    with pytest.raises(ValueError, match="C-contiguous"):
        classic.fk(qs, out=np.empty((10, 4, 8))[:, :, ::2])
    # An out= that shares memory with a batch's q is refused (rust-numpy's borrow checking).
    shared = np.zeros(16 * 200)
    with pytest.raises(ValueError, match="out: .*borrowed"):
        classic.fk(shared[: 6 * 200].reshape(200, 6), out=shared.reshape(200, 4, 4))


def test_single_call_out_arrays(classic, classic_runtime):
    """One configuration into out= (written under the GIL without borrow tracking): the same
    values as a new array, every check of the batch path, and fk_jacobian's (T, J) pair."""
    for robot in (classic, classic_runtime):
        q = within_limits(robot, 1, 9)[0]
        t, j = np.empty((4, 4)), np.empty((6, robot.dof))
        assert robot.fk(q, out=t) is t and np.array_equal(t, robot.fk(q))
        assert robot.jacobian(q, kind="body", out=j) is j
        assert np.array_equal(j, robot.jacobian(q, kind="body"))
        pair = (np.full((4, 4), np.nan), np.full((6, robot.dof), np.nan))
        rt, rj = robot.fk_jacobian(q, kind="body", order="v_omega", out=pair)
        assert rt is pair[0] and rj is pair[1]
        et, ej = robot.fk_jacobian(q, kind="body", order="v_omega")
        assert np.array_equal(rt, et) and np.array_equal(rj, ej)
        qs = within_limits(robot, 5, 10)
        bt, bj = np.empty((5, 4, 4)), np.empty((5, 6, robot.dof))
        robot.fk_jacobian(qs, out=(bt, bj))
        et, ej = robot.fk_jacobian(qs)
        assert np.array_equal(bt, et) and np.array_equal(bj, ej)
    q = within_limits(classic, 1, 11)[0]
    readonly = np.empty((4, 4))
    readonly.flags.writeable = False
    with pytest.raises(ValueError, match="out: the array is not writeable"):
        classic.fk(q, out=readonly)
    with pytest.raises(ValueError, match=r"out: expected shape \(4, 4\)"):
        classic.fk(q, out=np.empty((1, 4, 4)))
    with pytest.raises(TypeError, match="out: expected a float64"):
        classic.fk(q, out=[[0.0] * 4] * 4)
    with pytest.raises(ValueError, match="C-contiguous"):
        classic.fk(q, out=np.empty((4, 8))[:, ::2])
    with pytest.raises(TypeError, match=r"out: expected a tuple \(T_out, J_out\)"):
        classic.fk_jacobian(q, out=np.empty((4, 4)))
    # Two views of one buffer are refused before anything is written, one item or a batch.
    buf = np.zeros(16 + 36)
    with pytest.raises(ValueError, match="overlap"):
        classic.fk_jacobian(q, out=(buf[:16].reshape(4, 4), buf[:36].reshape(6, 6)))
    assert not buf.any()
    big = np.zeros(2 * (16 + 36))
    with pytest.raises(ValueError, match="out: "):
        classic.fk_jacobian(
            within_limits(classic, 2, 12), out=(big[:32].reshape(2, 4, 4), big[:72].reshape(2, 6, 6))
        )


def test_unaligned_and_byte_swapped_inputs_are_converted(classic):
    qs = within_limits(classic, 3, 13)
    ref = classic.fk(qs)
    raw = np.zeros(qs.size * 8 + 1, dtype=np.uint8)
    unaligned = raw[1:].view(np.float64).reshape(qs.shape)
    unaligned[...] = qs
    assert not unaligned.flags.aligned
    assert np.array_equal(classic.fk(unaligned), ref)
    assert np.array_equal(classic.fk(unaligned[0]), ref[0])
    swapped = qs.astype(qs.dtype.newbyteorder())
    assert np.array_equal(classic.fk(swapped), ref)
    assert np.array_equal(classic.fk(swapped[1]), ref[1])


def test_inputs_are_read_whatever_their_layout(classic):
    qs = within_limits(classic, 8, 7)
    ref = classic.fk(qs)
    wide = np.zeros((8, 12))
    wide[:, ::2] = qs
    assert np.array_equal(classic.fk(wide[:, ::2]), ref)  # a strided view
    assert np.array_equal(classic.fk(qs.tolist()), ref)  # lists
    assert np.array_equal(classic.fk(np.asfortranarray(qs)), ref)
    f32 = classic.fk(qs.astype(np.float32))  # converted to float64 first
    np.testing.assert_allclose(f32, classic.fk(qs.astype(np.float32).astype(np.float64)), atol=0)
    assert classic.fk(np.empty((0, 6))).shape == (0, 4, 4)


def test_pickled_robots_evaluate_the_same(classic, classic_runtime):
    for robot in (classic, classic_runtime):
        again = pickle.loads(pickle.dumps(robot))
        assert again.engine() == robot.engine()
        assert again.spec == robot.spec and again.file == robot.file
        q = within_limits(robot, 3, 8)
        assert np.array_equal(again.fk(q), robot.fk(q))


def test_properties(classic):
    assert classic.name == "psm_classic" and classic.dof == 6
    assert classic.joint_names[2] == "insertion"
    assert classic.default_frame == "tool_tip" and classic.frames[0] == "tool_tip"
    assert classic.lower.shape == (6,) and np.all(classic.lower < classic.upper)
    assert not classic.has_dynamics
    assert "psm_classic" in repr(classic)


def test_help_is_readable():
    """Docstrings with units and frames reach help(); signatures are introspectable."""
    import inspect

    assert "base frame" in poekin.Robot.fk.__doc__ and "(N, 4, 4)" in poekin.Robot.fk.__doc__
    assert "[omega; v]" in poekin.Robot.jacobian.__doc__
    assert "SpecError" in poekin.Robot.from_spec.__doc__
    params = inspect.signature(poekin.Robot.jacobian).parameters
    assert list(params)[:5] == ["self", "q", "frame", "kind", "order"]
    assert "IkResult" in poekin.Robot.ik.__doc__ and poekin.IkResult.__doc__
