"""The pieces of the fast path: the frozen plan and its bounded cache, the load vector g of the
one batched assembly, observables from g for a load anywhere on the table, and the process pool."""

from __future__ import annotations

import dataclasses
import multiprocessing

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from bs_pin.errors import BsPinError
from bs_pin.model.layout import LoadPoint, Workpiece
from bs_pin.model.machine import Machine
from bs_pin.solvers import sweep as fast
from bs_pin.solvers.analysis import analyse, lumped_system
from bs_pin.solvers.dense import solve_dense
from bs_pin.solvers.plan import (
    PLAN_CACHE_SIZE,
    assemble,
    layout_batch,
    plan_for,
    plan_sweep,
)
from bs_pin.solvers.sweep import solve, sweep

from ..conftest import configurations

TOL = 1e-9


def off_centre(batch, offset=(0.21, -0.13, 0.08)) -> np.ndarray:
    """(n, 3) [m] load points away from the table's centre of gravity (in all three axes)."""
    return batch.reference_points()["table"] + np.asarray(offset)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(configurations())
def test_load_vector_is_the_lumped_one(config) -> None:
    m, stroke, support, workpiece = config
    plan = plan_sweep(m, support, 3, workpiece.side if workpiece is not None else None)
    batch = layout_batch(plan, [stroke, m.stroke.min, m.stroke.max], [workpiece] * 3)
    points = off_centre(batch)
    _, _, g = assemble(plan, batch).physical(plan)
    _, _, g_off = assemble(plan, batch, load_point=points).physical(plan)
    for i in range(3):
        layout = batch.at(i)
        moved = dataclasses.replace(layout, load=LoadPoint("table", tuple(points[i]), (1.0, 0.0, 0.0)))
        np.testing.assert_allclose(g[i], lumped_system(layout).permuted_to(plan.labels).load, rtol=0, atol=1e-12)
        np.testing.assert_allclose(g_off[i], lumped_system(moved).permuted_to(plan.labels).load,
                                   rtol=0, atol=1e-12)


@pytest.mark.parametrize("segments, workpiece", [(3, None), (3, Workpiece(60.0, (0.25, -0.15), 0.15)),
                                                 (6, Workpiece(120.0, (-0.3, 0.2), 0.2))])
@pytest.mark.parametrize("support", ["fixed-fixed", "fixed-floating"])
def test_observables_come_from_g_for_a_load_off_the_centre(machine: Machine, support: str, segments: int,
                                                           workpiece: Workpiece | None) -> None:
    plan = plan_sweep(machine, support, segments, workpiece.side if workpiece is not None else None)
    strokes = np.linspace(machine.stroke.min, machine.stroke.max, 5)
    batch = layout_batch(plan, strokes, [workpiece] * len(strokes))
    points = off_centre(batch)
    assembled = assemble(plan, batch, load_point=points)
    targeted, full = solve_dense(plan, assembled), solve_dense(plan, assembled, shapes=True)
    centred = solve(plan, batch)
    np.testing.assert_array_equal(targeted.feed_mode, full.feed_mode)
    for i in range(len(strokes)):
        layout = batch.at(i)
        plain = analyse(dataclasses.replace(layout, load=LoadPoint("table", tuple(points[i]), (1.0, 0.0, 0.0))))
        assert targeted.feed_mode_hz[i] == pytest.approx(plain.feed_mode_hz, rel=TOL)
        assert targeted.feed_mode[i] == plain.feed_mode
        assert targeted.static_axial_stiffness_n_per_m[i] == pytest.approx(plain.static_axial_stiffness_n_per_m, rel=TOL)
        # the load point matters: along x away from the centre of gravity the stiffness differs
        assert abs(targeted.static_axial_stiffness_n_per_m[i] / centred.static_axial_stiffness_n_per_m[i] - 1) > 1e-6


def test_the_plan_is_frozen(machine: Machine) -> None:
    plan = plan_sweep(machine)
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.nv = 0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        plan.end_piece[0, 0, 0] = 2.0
    assert plan.nv == len(plan.labels) == 6 * len(plan.body_order)


def test_the_plan_cache_is_bounded(machine: Machine) -> None:
    plan_for.cache_clear()
    first = plan_for(machine, "fixed-fixed", 3, None)
    assert plan_for(machine, "fixed-fixed", 3, None) is first  # built once
    for i in range(PLAN_CACHE_SIZE + 3):
        plan_for(dataclasses.replace(machine, name=f"variant {i}"), "fixed-fixed", 3, None)
    info = plan_for.cache_info()
    assert info.maxsize == PLAN_CACHE_SIZE and info.currsize == PLAN_CACHE_SIZE
    assert plan_for(machine, "fixed-fixed", 3, None) is not first  # the oldest one went


def test_a_batch_of_another_plan_is_refused(machine: Machine) -> None:
    with pytest.raises(ValueError, match="not a layout of this sweep plan"):
        assemble(plan_sweep(machine, segments=3), layout_batch(plan_sweep(machine, segments=4), [0.9]))


@pytest.mark.slow
def test_jobs_2_on_a_pool_equals_jobs_1(machine: Machine, monkeypatch) -> None:
    monkeypatch.setattr(fast, "POOL_MIN_SECONDS", 0.0)  # this short sweep on a pool too
    strokes = np.linspace(machine.stroke.min, machine.stroke.max, 20)
    workpieces = [Workpiece(float(m), (0.2, -0.1), 0.15) for m in np.linspace(5.0, 150.0, 20)]
    for segments, shapes in ((3, False), (6, True)):
        workers: list[int] = []  # pool processes alive at each tick of the progress
        one = sweep(machine, strokes, "fixed-floating", workpieces, segments, shapes=shapes, jobs=1)
        two = sweep(machine, strokes, "fixed-floating", workpieces, segments, shapes=shapes, jobs=2,
                    progress=lambda: workers.append(len(multiprocessing.active_children())))
        assert len(workers) == len(strokes) and max(workers) == 2
        # the pool's workers run one BLAS thread, this process the default: at 2+ threads
        # OpenBLAS may split a product differently (3.7e-14 measured at nv = 144), so floats
        # within 1e-12 and integers (mode numbers) exactly
        for field in dataclasses.fields(one):
            a, b = getattr(one, field.name), getattr(two, field.name)
            if a is None or b is None:
                assert a is None and b is None, field.name
            elif np.asarray(a).dtype.kind == "f":
                np.testing.assert_allclose(a, b, rtol=1e-12, atol=0.0, err_msg=field.name)
            else:
                np.testing.assert_array_equal(a, b, err_msg=field.name)


def test_a_pool_only_for_sweeps_it_speeds_up() -> None:
    assert fast.task_size(100_000, 24, 1) is None  # one job
    assert fast.task_size(475, 24, 2) is None  # the paper's surface map: ~20 ms, under the start-up
    assert fast.task_size(4000, 126, 2) == 81  # 20 screw bodies, dense: 1.24 ms each, tasks of 0.1 s
    assert fast.task_size(475, 204, 2) is None  # 33 bodies, banded: 2.1 ms each, ~1 s in all
    assert fast.task_size(2000, 204, 2) == 47  # 4.3 s: tasks of 0.1 s
    assert fast.task_size(120_000, 24, 2) == 2071  # 58 tasks of 0.1 s, not 16 of 0.36 s


def test_bad_jobs_names_no_command_line_flag(machine: Machine) -> None:
    with pytest.raises(BsPinError, match=r"^jobs = 0: must be a positive integer$"):
        sweep(machine, [0.9], "fixed-fixed", jobs=0)


def test_an_unknown_path_or_backend_is_refused_word_for_word(machine: Machine) -> None:
    from bs_pin.errors import ArgumentError

    with pytest.raises(ArgumentError) as info:
        sweep(machine, [0.9], path="abaqus")
    assert str(info.value) == "path must be one of ('fast', 'multibody', 'lumped'), not 'abaqus'"
    assert (info.value.field, info.value.value, info.value.allowed) == (
        "path", "abaqus", "one of ('fast', 'multibody', 'lumped')")
    plan = plan_for(machine)
    with pytest.raises(ArgumentError) as info:
        solve(plan, layout_batch(plan, [0.9]), backend="sparse")
    assert str(info.value) == "backend = 'sparse': must be one of dense, banded, feed"
    assert (info.value.field, info.value.value, info.value.allowed) == ("backend", "sparse", "dense, banded, feed")


@pytest.mark.parametrize("path", ["multibody", "lumped"])
def test_every_path_gives_one_result_type_with_shapes_and_kinds(machine: Machine, path: str) -> None:
    """A plain path's sweep carries the same fields as the fast path's: its energies classify
    its modes as the fast path's do, in its own coordinate order."""
    fast_result = sweep(machine, [0.4, 1.0], "fixed-floating", shapes=True)
    plain = sweep(machine, [0.4, 1.0], "fixed-floating", shapes=True, path=path)
    np.testing.assert_allclose(plain.feed_mode_hz, fast_result.feed_mode_hz, rtol=TOL)
    np.testing.assert_array_equal(plain.feed_mode, fast_result.feed_mode)
    assert fast.sweep_mode_kinds(plain, 6) == fast.sweep_mode_kinds(fast_result, 6)
    assert plain.energy.shape == plain.shapes.shape == (2, 24, 24) and len(plain.labels) == 24
    np.testing.assert_allclose(plain.energy.sum(axis=1), 1.0, rtol=1e-12)
    assert plain.certified.all() and not plain.fallback.any()


def test_a_feed_mode_switch_is_a_low_mac_not_a_new_number() -> None:
    """feed_mode_switches reads the reduced feed shapes: a new mode number with the same shape
    (a crossing) is none, a shape at right angles to the one before is one, on every path."""
    from bs_pin.solvers.plan import SweepResult

    y = np.array([[1.0, 0.0], [0.99, np.sqrt(1 - 0.99**2)], [0.0, 1.0]])
    r = SweepResult(np.zeros(3), np.zeros((3, 2)), np.array([1, 0, 0]), np.array([100.0, 99.0, 50.0]),
                    np.ones(3), feed_reduced=y)
    assert fast.feed_mode_switches(r) == [{"index": 2, "from_number": 1, "to_number": 1, "from_hz": 99.0,
                                           "to_hz": 50.0, "mac": pytest.approx((0.99 * 0.0 + np.sqrt(1 - 0.99**2)) ** 2)}]
    with pytest.raises(ValueError, match="needs the shapes"):
        fast.feed_mode_switches(dataclasses.replace(r, feed_reduced=None))


@pytest.mark.parametrize("path", ["multibody", "lumped"])
def test_every_path_carries_the_reduced_feed_shape(machine: Machine, path: str) -> None:
    a = sweep(machine, [0.4, 0.41], "fixed-fixed", shapes=True)
    b = sweep(machine, [0.4, 0.41], "fixed-fixed", shapes=True, path=path)
    for r in (a, b):
        np.testing.assert_allclose(np.linalg.norm(r.feed_reduced, axis=1), 1.0, rtol=1e-12)
        assert fast.feed_mode_switches(r) == []
    # the same mode shape from every path, up to sign (the coordinate orders differ: by label)
    order = [b.labels.index(label) for label in a.labels]
    np.testing.assert_allclose(np.abs(a.feed_reduced @ b.feed_reduced[:, order].T).diagonal(), 1.0, rtol=1e-9)


# ------------------------------------- what the plan relies on in Pinocchio's model, checked
def _plan_refuses(machine: Machine, message: str) -> None:
    from bs_pin.errors import ModelError

    with pytest.raises(ModelError) as info:
        plan_sweep(machine, "fixed-fixed")
    assert str(info.value) == message


def test_the_plan_refuses_a_pinocchio_model_not_of_the_form_the_assembly_relies_on(machine: Machine,
                                                                                   monkeypatch) -> None:
    """Each check of ``plan_sweep`` on Pinocchio's model, made to fail by as little as it can see:
    a body's coordinates out of order; a bushing end's Jacobian, the load vector on the load body
    and the load vector elsewhere each 1e-9 off (above the checks' 1e-12, below numpy's default
    tolerance of 1e-8); the load point 1e-9 off the load body's centre of gravity. A Pinocchio
    or URDF change of this kind is a wrong assembly of every sweep, so each is refused."""
    import types

    from bs_pin.engines import multibody
    from bs_pin.model.layout import LayoutBatch
    from bs_pin.model.urdf import layout_to_urdf

    plan_sweep(machine, "fixed-fixed")  # as it is: accepted
    real_load, real_ends, real_g = multibody.load_multibody, multibody.relative_jacobians_by_end, multibody.load_vector

    def swapped(text):
        mb = real_load(text)
        labels = list(mb.dof_labels)
        labels[1], labels[2] = labels[2], labels[1]  # the first body's y and z (its x stays first)
        return types.SimpleNamespace(dof_labels=labels, model=mb.model)

    with monkeypatch.context() as m:
        m.setattr(multibody, "load_multibody", swapped)
        _plan_refuses(machine, "fast path: every body must be one free-flyer of 6 coordinates")

    def nudged_ends(mb):
        ends = [list(pair) for pair in real_ends(mb)]
        ends[0][1] = ends[0][1].copy()
        ends[0][1][0, :] += 1e-9  # every column: whichever the end's body is
        return [tuple(pair) for pair in ends]

    layout = mid_layout(machine)
    first = layout.bushings[0]
    with monkeypatch.context() as m:
        m.setattr(multibody, "relative_jacobians_by_end", nudged_ends)
        _plan_refuses(machine, f"fast path: Pinocchio's Jacobian of bushing {first.name!r} on {first.body_b!r} "
                               "is not a rigid-body transfer of a world-aligned free body")

    load_body = layout.load.body
    message = f"fast path: Pinocchio's load vector is not a rigid-body transfer to the load point of {load_body!r}"
    labels = list(real_load(layout_to_urdf(layout)).dof_labels)
    col = labels.index((load_body, "x"))
    # on the load body (its y: 0 for a load along x, where numpy's relative tolerance gives no
    # slack) and on the coordinate next to its six
    for where in (col + 1, col + 6 if col + 6 < len(labels) else col - 1):
        with monkeypatch.context() as m:
            m.setattr(multibody, "load_vector", lambda mb, where=where: real_g(mb) + 1e-9 * (np.arange(len(real_g(mb))) == where))
            _plan_refuses(machine, message)

    real_at = LayoutBatch.at

    def off_centre_load(self, i):
        layout = real_at(self, i)
        point = tuple(np.asarray(layout.load.point_world) + (0.0, 0.0, 1e-9))
        return dataclasses.replace(layout, load=dataclasses.replace(layout.load, point_world=point))

    with monkeypatch.context() as m:
        m.setattr(LayoutBatch, "at", off_centre_load)
        _plan_refuses(machine, f"fast path: the layout's load point is not the centre of gravity of {load_body!r}")


def mid_layout(machine: Machine):
    from bs_pin.model.layout import build_layout

    return build_layout(machine, 0.5 * (machine.stroke.min + machine.stroke.max), "fixed-fixed")


def test_a_result_truncated_keeps_everything_but_the_modes_above(machine: Machine) -> None:
    """``truncated(k)``: the lowest k modes, every other field as it was; a feed mode at k or
    above (not among the k kept) is refused."""
    from bs_pin.errors import ModelError

    full = sweep(machine, [0.5, 0.9], shapes=True)
    k = int(full.feed_mode.max()) + 1
    cut = full.truncated(k)
    assert cut.frequencies_hz.shape == (2, k) and cut.shapes.shape[2] == k and cut.energy.shape[2] == k
    np.testing.assert_array_equal(cut.frequencies_hz, full.frequencies_hz[:, :k])
    for field in ("strokes_m", "feed_mode", "feed_mode_hz", "static_axial_stiffness_n_per_m", "certified",
                  "fallback", "feed_reduced"):
        np.testing.assert_array_equal(getattr(cut, field), getattr(full, field))
    assert (cut.labels, cut.coordinate_kinds) == (full.labels, full.coordinate_kinds) and cut.labels is not None
    with pytest.raises(ModelError) as info:
        full.truncated(k - 1)  # the highest feed mode is mode k - 1 (from 0): not kept
    assert str(info.value) == "internal: a feed mode beyond the modes kept"


def test_a_plan_takes_pinocchios_pieces_up_to_its_largest_model_exactly(machine: Machine, monkeypatch) -> None:
    """Up to PINOCCHIO_MAX_DOF = 150 coordinates (N = 24 screw bodies and the table) the plan
    reads Pinocchio's Jacobians; from N = 25 on the rigid transfers (Pinocchio's Data would cost
    66 nv^3 bytes)."""
    from bs_pin.engines import multibody
    from bs_pin.solvers.plan import PINOCCHIO_MAX_DOF

    assert PINOCCHIO_MAX_DOF == 6 * (24 + 1)
    real, loads = multibody.load_multibody, []
    monkeypatch.setattr(multibody, "load_multibody", lambda text: loads.append(1) or real(text))
    plan_sweep(machine, "fixed-fixed", 24)
    assert loads == [1]
    plan_sweep(machine, "fixed-fixed", 25)
    assert loads == [1]


def test_a_batch_of_another_model_is_refused_by_the_assembly(machine: Machine) -> None:
    """A batch of another screw (other bodies) assembled on a plan: one error naming the batch by
    its machine and saying what the plan has."""
    from bs_pin.errors import ArgumentError

    plan = plan_for(machine)
    other = layout_batch(plan_for(machine, "fixed-fixed", 4), [0.5])
    with pytest.raises(ArgumentError) as info:
        assemble(plan, other)
    assert str(info.value) == "the batch is not a layout of this sweep plan (other bodies or springs)"
    assert (info.value.field, info.value.value, info.value.allowed) == (
        "batch", machine.name, f"the {len(plan.body_order)} bodies and {plan.n_springs} springs of the plan")


def test_the_closed_form_inverse_cholesky_says_not_definite_with_nan_and_no_warning() -> None:
    """Of a matrix that is not positive definite (a negative pivot; a zero one) the 3 x 3
    closed form gives NaN or inf, silently: the caller refuses the body by name
    (:func:`mass_factors`), a numpy RuntimeWarning would only be noise beside it."""
    import warnings

    from bs_pin.solvers.plan import inverse_cholesky3

    spd = np.array([[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]])
    np.testing.assert_allclose(inverse_cholesky3(spd) @ np.linalg.cholesky(spd), np.eye(3), atol=1e-15)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for bad in (np.diag([-1.0, 1.0, 1.0]), np.diag([0.0, 1.0, 1.0])):
            assert not np.all(np.isfinite(inverse_cholesky3(bad)))


def test_the_fast_path_assembles_pinocchios_own_pieces(machine: Machine, monkeypatch) -> None:
    """The fast path is the Pinocchio path batched: its spring ends and load vector are
    Pinocchio's Jacobians, not the rigid transfers they are checked against. Nudged by 5e-13
    (below the check's 1e-12), Pinocchio's pieces move the assembly's by as much."""
    from bs_pin.engines import multibody

    plan = plan_sweep(machine, "fixed-fixed")
    base = assemble(plan, layout_batch(plan, [0.5]))
    real_ends, real_g = multibody.relative_jacobians_by_end, multibody.load_vector
    monkeypatch.setattr(multibody, "relative_jacobians_by_end",
                        lambda mb: [tuple(None if j is None else j * (1 + 5e-13) for j in pair) for pair in real_ends(mb)])
    monkeypatch.setattr(multibody, "load_vector", lambda mb: real_g(mb) * (1 + 5e-13))
    nudged_plan = plan_sweep(machine, "fixed-fixed")
    nudged = assemble(nudged_plan, layout_batch(nudged_plan, [0.5]))
    assert not np.array_equal(nudged.ends, base.ends) and not np.array_equal(nudged.h, base.h)
    np.testing.assert_allclose(nudged.ends, base.ends, rtol=1e-12, atol=0)
    np.testing.assert_allclose(nudged.h, base.h, rtol=1e-12, atol=0)


def test_the_dense_shortcut_drops_only_the_rows_without_stiffness(machine: Machine) -> None:
    """The springs' rows of zero stiffness carry no energy and go; every other row stays, one of
    exactly 1 N*m/rad too (a coupling of 1 N*m/rad, absurd but valid arithmetic): the fast path
    equals the lumped one there. The shortcut's index arrays up to DENSE_MAX_DOF = 96 coordinates
    exactly (N = 15), none from N = 16."""
    from bs_pin.solvers.plan import DENSE_MAX_DOF

    soft = dataclasses.replace(machine, coupling=dataclasses.replace(machine.coupling, torsion=1.0))
    plan = plan_sweep(soft, "fixed-fixed")
    k_ref = np.concatenate([b.stiffness[0] for b in layout_batch(plan, [0.5]).bushings])
    np.testing.assert_array_equal(plan.rows_kept, np.flatnonzero(k_ref != 0.0))
    np.testing.assert_array_equal(plan.rows_dropped, np.flatnonzero(k_ref == 0.0))
    assert len(plan.rows_dropped) > 0  # the coupling's five zero rows at least
    assert 1.0 in k_ref[plan.rows_kept]
    fast_result = sweep(soft, [0.5, 0.9])
    lumped = sweep(soft, [0.5, 0.9], path="lumped")
    np.testing.assert_allclose(fast_result.static_axial_stiffness_n_per_m, lumped.static_axial_stiffness_n_per_m, rtol=1e-9)
    assert DENSE_MAX_DOF == 6 * (15 + 1)
    assert len(plan_sweep(machine, "fixed-fixed", 15).d_index) > 0
    assert len(plan_sweep(machine, "fixed-fixed", 16).d_index) == 0
