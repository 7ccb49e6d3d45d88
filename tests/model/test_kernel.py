"""The numba collision kernel against Pinocchio's placements and coal's verdicts.

Coal is the reference: a pair collides when coal, with the checker's security
margin ``-PENETRATION_TOLERANCE``, says so. The kernel must never prove
"free" where coal collides, nor "colliding" where coal is free; what it
cannot prove it hands to coal, and its share is reported and bounded.
"""

from dataclasses import replace

import numpy as np
import pytest

from detumbler.errors import InvalidInputError, ModelError
from detumbler.model.collision import Box, CollisionChecker, Cylinder, Sphere
from detumbler.model.kernel import COLLIDING, FREE, UNCERTAIN, CollisionKernel, kernel_support
from detumbler.model.primitives import BOX, CAPSULE, CYLINDER, SPHERE, classify_pair
from detumbler.model.robot import load_robot
from detumbler.model.segments import Segments, visiting_order
from detumbler.model.urdfgen import PENETRATION_TOLERANCE

TOL = PENETRATION_TOLERANCE
MARGIN = 1e-5
START = np.array([np.pi / 4, 0, np.pi, 0, np.pi / 2, 0])
GOAL = np.array([0, np.pi / 2, 0, 0, np.pi / 2, 0])

#: Obstacles of every kind, near the arm's reach.
OBSTACLES = (
    Cylinder(radius=0.12, length=1.6, position=(0.9, 0.4, 0.8)),
    Box(size=(0.4, 0.3, 0.5), position=(-0.9, 0.5, 1.6), rpy=(0.3, 0.2, 0.1)),
    Sphere(radius=0.25, position=(0.3, -1.2, 1.9)),
)


@pytest.fixture(scope="module")
def checker() -> CollisionChecker:
    return CollisionChecker(obstacles=OBSTACLES)


def test_placements_match_pinocchio(checker: CollisionChecker) -> None:
    import pinocchio as pin

    assert checker.kernel is not None
    model, gmodel = checker.robot.model, checker.geometry_model
    data, gdata = model.createData(), pin.GeometryData(gmodel)
    Q = np.random.default_rng(0).uniform(-np.pi, np.pi, (120, 6))
    # States that repeat the previous one's angles but for one joint: the
    # kernel reuses the unchanged joints' placements from the previous call.
    Q[1::3] = Q[0::3]
    Q[1::3, 5] += 0.3
    Q[2::3, 1:] = Q[1::3, 1:]
    for q in Q:
        R, p = checker.kernel.placements(q)
        pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, gmodel, gdata)
        for g, M in enumerate(gdata.oMg):
            np.testing.assert_allclose(R[g], M.rotation, rtol=0, atol=1e-12)
            np.testing.assert_allclose(p[g], M.translation, rtol=0, atol=1e-12)


def _coal_shape(kind: int, dims: np.ndarray):  # type: ignore[no-untyped-def]
    import coal

    if kind == SPHERE:
        return coal.Sphere(dims[0])
    if kind == CAPSULE:
        return coal.Capsule(dims[0], 2 * dims[1])
    if kind == CYLINDER:
        return coal.Cylinder(dims[0], 2 * dims[1])
    return coal.Box(*(2 * dims))


def _coal_collides(shapes, R, C) -> bool:  # type: ignore[no-untyped-def]
    import coal

    req = coal.CollisionRequest()
    req.security_margin = -TOL
    res = coal.CollisionResult()
    tf = [coal.Transform3s(R[i], C[i]) for i in range(2)]
    return bool(coal.collide(shapes[0], tf[0], shapes[1], tf[1], req, res))


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    Qm, Rm = np.linalg.qr(rng.normal(size=(3, 3)))
    Qm = Qm * np.sign(np.diag(Rm))
    return Qm * np.linalg.det(Qm)


def test_pair_proofs_agree_with_coal_near_contact() -> None:
    """Seeded pairs of every kind, moved to coal's contact boundary by bisection."""
    rng = np.random.default_rng(1)
    counts = np.zeros(3, dtype=int)
    far = np.zeros(3, dtype=int)
    for _ in range(400):
        K = rng.integers(0, 4, 2)
        D = np.zeros((2, 3))
        for i in range(2):
            D[i, :2] = rng.uniform(0.03, 0.5, 2)
            if K[i] == BOX:
                D[i, 2] = rng.uniform(0.03, 0.5)
        R = np.stack([_random_rotation(rng), _random_rotation(rng)])
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        shapes = [_coal_shape(int(K[i]), D[i]) for i in range(2)]
        lo, hi = 0.0, 3.0  # centre distance along u: colliding at lo, free at hi
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            C = np.stack([np.zeros(3), mid * u])
            lo, hi = (mid, hi) if _coal_collides(shapes, R, C) else (lo, mid)
        for offset in rng.uniform(-3e-3, 3e-3, 6).tolist() + [0.0, -0.05, 0.05]:
            C = np.stack([np.zeros(3), (hi + offset) * u])
            code = classify_pair(K, R, C, D, 0, 1, TOL, MARGIN)
            (far if abs(offset) > 0.01 else counts)[code] += 1
            if code == FREE:
                assert not _coal_collides(shapes, R, C), (K, D, R, C)
            elif code == COLLIDING:
                assert _coal_collides(shapes, R, C), (K, D, R, C)
    # 5 cm from coal's boundary the kernel decides (nearly) every pair;
    # within 3 mm it leaves some to coal (about a third, see the README).
    assert far[UNCERTAIN] <= 0.01 * far.sum(), far
    assert counts[FREE] > 0 and counts[COLLIDING] > 0


def _bisected(checker: CollisionChecker, n: int, seed: int) -> np.ndarray:
    """States within 1e-9 rad of coal's boundary, found between a free and a colliding state."""
    rng = np.random.default_rng(seed)
    Q = rng.uniform(-np.pi, np.pi, (4 * n, 6))
    ok = checker.coal_states_free(Q)
    free, hit = Q[ok][:n], Q[~ok][:n]
    m = min(len(free), len(hit))
    a, b = free[:m].copy(), hit[:m].copy()
    for _ in range(32):
        mid = 0.5 * (a + b)
        good = checker.coal_states_free(mid)
        a[good] = mid[good]
        b[~good] = mid[~good]
    return np.vstack([a, b])


def _cross_check(checker: CollisionChecker, Q: np.ndarray, boundary: bool = False) -> float:
    """Assert the kernel's proofs agree with coal; return the share left to coal.

    Off the boundary the checker's answers must equal coal's. On it (states
    1e-9 rad from coal's switch) coal's own answer depends on its warm start,
    so only the kernel's proofs are compared.
    """
    assert checker.kernel is not None
    codes = checker.kernel.classify_states(np.ascontiguousarray(Q))
    ref = checker.coal_states_free(Q)
    assert not np.any((codes == FREE) & ~ref), Q[(codes == FREE) & ~ref][:3]
    assert not np.any((codes == COLLIDING) & ref), Q[(codes == COLLIDING) & ref][:3]
    if not boundary:
        np.testing.assert_array_equal(checker.states_free(Q), ref)
    return float(np.mean(codes == UNCERTAIN))


def _benchmark_states() -> np.ndarray:
    """Start and goal of every deck query, and their straight segments at 0.01 rad."""
    from detumbler_bench import experiments

    rows = [START, GOAL]
    for name in ("deck-obstacle", "deck-random"):
        exp = experiments.get(name)
        for q in exp.build(exp.queries, exp.seed):
            k = int(np.ceil(np.linalg.norm(q.goal - q.start) / 0.01))
            S = q.start + np.linspace(0, 1, k + 1)[:, None] * (q.goal - q.start)
            rows.extend(q.base.to_full(S))
    return np.array(rows)


def test_robot_kernel_agrees_with_coal(checker: CollisionChecker) -> None:
    rng = np.random.default_rng(2)
    uncertain = _cross_check(checker, rng.uniform(-np.pi, np.pi, (3000, 6)))
    assert uncertain < 0.05
    near = _bisected(checker, 300, 3)
    _cross_check(checker, near, boundary=True)


def test_benchmark_queries_agree_with_coal() -> None:
    from detumbler_bench.experiments import deck_obstacles

    deck = CollisionChecker(obstacles=deck_obstacles())
    assert deck.backend == "kernel"
    _cross_check(deck, _benchmark_states())


@pytest.mark.slow
def test_robot_kernel_agrees_with_coal_large(checker: CollisionChecker) -> None:
    rng = np.random.default_rng(4)
    _cross_check(checker, rng.uniform(-np.pi, np.pi, (50000, 6)))
    _cross_check(checker, _bisected(checker, 3000, 5), boundary=True)


def test_scalar_entry_matches_the_batch(checker: CollisionChecker) -> None:
    Q = np.random.default_rng(7).uniform(-3, 3, (600, 6))
    want = checker.states_free(Q)
    np.testing.assert_array_equal([checker.state_free(list(q)) for q in Q], want)
    np.testing.assert_array_equal([not checker.in_collision(q) for q in Q], want)


def test_checked_entries_refuse_bad_configurations(checker: CollisionChecker) -> None:
    # The kernel and the checker's batch entries take what a problem checked;
    # the checker's own checked entries refuse the rest.
    with pytest.raises(InvalidInputError, match=r"\(n, 6\)"):
        checker.coal_states_free(np.zeros((3, 5)))
    with pytest.raises(InvalidInputError, match="finite"):
        checker.coal_states_free(np.full((1, 6), np.nan))
    with pytest.raises(InvalidInputError, match="finite"):
        checker.in_collision(np.full(6, np.nan))


def test_backends_select_and_refuse() -> None:
    assert CollisionChecker().backend == "kernel"
    coal_only = CollisionChecker(backend="coal")
    assert coal_only.backend == "coal" and coal_only.kernel is None
    with pytest.raises(InvalidInputError, match="backend"):
        CollisionChecker(backend="gpu")


def test_non_primitive_geometry_falls_back_to_coal() -> None:
    import coal
    import pinocchio as pin

    robot = load_robot()
    gmodel = robot.collision_model.copy()
    blob = pin.GeometryObject("blob", 3, 3, pin.SE3.Identity(), coal.Ellipsoid(0.1, 0.2, 0.3))
    index = gmodel.addGeometryObject(blob)
    gmodel.addCollisionPair(pin.CollisionPair(0, index))
    odd = replace(robot, collision_model=gmodel)
    assert CollisionChecker(odd).backend == "coal"
    with pytest.raises(InvalidInputError, match="blob.*Ellipsoid"):
        CollisionChecker(odd, backend="kernel")
    pairs = [(0, index)]
    assert "Ellipsoid" in (kernel_support(robot.model, gmodel, pairs) or "")
    with pytest.raises(ModelError, match="cannot check"):
        CollisionKernel(robot.model, gmodel, pairs, TOL)


def test_kernel_takes_the_active_pairs_of_the_geometry_model() -> None:
    import pinocchio as pin

    robot = load_robot()
    full = CollisionChecker(robot)
    # States where coal finds only platform pairs colliding.
    Q = np.random.default_rng(8).uniform(-np.pi, np.pi, (400, 6))
    deck_only = [
        q
        for q in Q
        if (pairs := full.colliding_pairs(q)) and all("platform" in a + b for a, b in pairs)
    ]
    assert len(deck_only) > 10
    gmodel = robot.collision_model.copy()
    names = [g.name for g in gmodel.geometryObjects]
    keep = [
        (p.first, p.second)
        for p in gmodel.collisionPairs
        if "platform" not in names[p.first] + names[p.second]
    ]
    gmodel.removeAllCollisionPairs()
    for a, b in keep:
        gmodel.addCollisionPair(pin.CollisionPair(a, b))
    without_deck = CollisionChecker(replace(robot, collision_model=gmodel))
    assert without_deck.backend == "kernel"
    assert without_deck.states_free(np.array(deck_only)).all()
    assert not full.states_free(np.array(deck_only)).any()


def test_visiting_order_visits_every_state_once() -> None:
    for n in range(1, 70):
        for start in (True, False):
            order = visiting_order(n, start)
            assert order[0] == n
            assert sorted(order) == list(range(0 if start else 1, n + 1))
    assert visiting_order(9, False) == (9, 8, 4, 2, 6, 1, 3, 5, 7)


@pytest.mark.parametrize("backend", ["kernel", "coal"])
def test_segments_free_is_every_state_free_and_in_bounds(backend: str) -> None:
    """The early-exit motion check against checking every interpolated state."""
    checker = CollisionChecker(obstacles=OBSTACLES, backend=backend)
    rng = np.random.default_rng(11)
    m = 150 if backend == "kernel" else 60
    A = rng.uniform(-np.pi, np.pi, (m, 6))
    B = A + rng.normal(0.0, 0.4, (m, 6))
    B[: m // 3] = A[: m // 3] + rng.normal(0.0, 0.05, (m // 3, 6))  # short ones
    counts = rng.integers(1, 25, m)
    lower = np.full(6, -np.pi)
    upper = np.array([np.pi, np.pi, np.pi, np.inf, np.inf, 2.5])  # some leave the bounds
    for start in (True, False):
        for exact in (True, False):
            segments = Segments.checked(A, B, counts, include_start=start, exact_end=exact)
            got = checker.segments_free(segments, lower, upper)
            want = [
                bool(np.all((S >= lower) & (S <= upper)) and checker.coal_states_free(S).all())
                for S in (segments.segment(i) for i in range(m))
            ]
            assert 0.1 < np.mean(want) < 0.9
            np.testing.assert_array_equal(got, want)


def test_segments_are_checked_once_at_the_boundary() -> None:
    A, B = np.zeros((2, 6)), np.ones((2, 6))
    with pytest.raises(InvalidInputError, match="counts"):
        Segments.checked(A, B, [1, 0])
    with pytest.raises(InvalidInputError, match="counts"):
        Segments.checked(A, B, [1])
    with pytest.raises(InvalidInputError, match="counts"):
        Segments.checked(A, B, [1.5, 2.0])
    with pytest.raises(InvalidInputError, match="equal shapes"):
        Segments.checked(A, B[:1], [1, 1])
    with pytest.raises(InvalidInputError, match=r"\(n, 6\)"):
        Segments.checked(A, np.ones((2, 5)), [1, 1], dim=6)


def test_scalar_entry_takes_any_real_numbers(checker: CollisionChecker) -> None:
    q = [0, 1, 0, 0, 1, 0]  # ints
    want = bool(checker.states_free(np.array([q], dtype=float))[0])
    assert checker.state_free(q) == want
    assert checker.state_free((np.float32(0.0), 1.0, 0, 0.0, 1, 0)) == want
    assert checker.state_free(np.array(q, dtype=float)) == want
    with pytest.raises(InvalidInputError, match="6 angles"):
        checker.state_free(q[:5])


def test_compiled_modules_name_the_sources_they_inline() -> None:
    # numba's on-disk cache notices edits to a function's own file only: a
    # module compiling another's functions into its own names that file's
    # digest, so that editing it means editing this one too.
    import hashlib
    from pathlib import Path

    from detumbler.model import classify, placements

    for module in (placements, classify):
        here = Path(module.__file__).parent
        for name, digest in module.INLINES.items():
            now = hashlib.sha256((here / name).read_bytes()).hexdigest()
            assert now == digest, f"{module.__name__}.INLINES[{name!r}]: update to {now}"
