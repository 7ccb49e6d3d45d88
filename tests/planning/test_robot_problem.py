"""RobotProblem: any URDF arm as a planning problem (bounds, coal validity, limits, errors)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import detumbler
from detumbler import Box, Sphere
from detumbler.errors import InvalidInputError, InvalidStateError, ModelError
from detumbler.model.urdf_model import robot_data_files
from detumbler.planning.robot_problem import DEFAULT_ACCELERATION, Mesh, RobotProblem
from detumbler.protocol import PlanningProblem

# Two links in a horizontal plane: a revolute shoulder (z axis, limits +-2.5 rad,
# velocity 1.5 rad/s, effort 20 N m) carrying a 1 m bar, and a continuous
# elbow carrying a 0.5 m bar; an extra fixed "tool" link at the bar's end.
ARM = (Path(__file__).resolve().parents[1] / "data" / "planar.urdf").read_text()


@pytest.fixture
def arm(tmp_path: Path) -> Path:
    path = tmp_path / "planar.urdf"
    path.write_text(ARM)
    return path


@pytest.fixture(scope="module")
def ur5() -> RobotProblem:
    return RobotProblem.from_robot_data("ur5_limited")


def test_bounds_and_limits_come_from_the_urdf(arm: Path) -> None:
    p = RobotProblem.from_urdf(arm, start=[0.0, 0.5], goal=[1.0, -0.5])
    assert isinstance(p, PlanningProblem)
    assert p.joints == ("shoulder", "elbow")
    # the continuous elbow is bounded to one turn (no wrap-around metric yet)
    np.testing.assert_array_equal(p.lower, [-2.5, -math.pi])
    np.testing.assert_array_equal(p.upper, [2.5, math.pi])
    np.testing.assert_array_equal(p.velocity_limits, [1.5, 3.0])
    np.testing.assert_array_equal(p.effort_limits, [20.0, 5.0])
    np.testing.assert_array_equal(p.acceleration_limits, [DEFAULT_ACCELERATION] * 2)
    # Pinocchio stores the continuous joint as (cos, sin)
    q = p.to_full([0.3, 2.0])[0]
    np.testing.assert_allclose(q, [0.3, math.cos(2.0), math.sin(2.0)])


def test_obstacle_collisions_match_the_geometry(arm: Path) -> None:
    # A sphere of radius 0.1 at (0, 1.2, 0): the upper bar (x in [0.2, 1.0]
    # along its own axis, half-width 0.025) hits it when rotated to ~90 deg.
    p = RobotProblem.from_urdf(arm, obstacles=[Sphere(0.1, (0.0, 0.6, 0.0))], start=[0.0, 0.0])
    angles = np.linspace(-2.5, 2.5, 501)
    Q = np.column_stack([angles, np.zeros_like(angles)])
    got = p.states_free(Q)
    # independent: distance from the sphere centre to the bar's axis segment
    # [0.2, 1.0] x (cos, sin); with the elbow straight the fore bar lies beyond 1.1 m
    c = np.array([0.0, 0.6])
    u = np.column_stack([np.cos(angles), np.sin(angles)])
    s = np.clip(u @ c, 0.2, 1.0)
    dist = np.linalg.norm(s[:, None] * u - c, axis=1)
    expected = dist > 0.1 + 0.025
    near = np.abs(dist - 0.125) < 0.03  # the box's corners: skip a thin band
    assert np.array_equal(got[~near], expected[~near])
    assert not expected.all() and expected.any()
    assert all(p.state_free(list(q)) == g for q, g in zip(Q[::25], got[::25], strict=True))


def test_padding_is_a_collision_margin(arm: Path) -> None:
    # the upper bar's top face is at z = 0.025; a ball of r 0.05 at z = 0.125 clears it by 0.05
    ball = [Sphere(0.05, (0.6, 0.0, 0.125))]
    assert RobotProblem.from_urdf(arm, obstacles=ball, padding=0.04).states_free([[0.0, 0.0]])[0]
    with pytest.raises(InvalidStateError, match="upper_0 - obstacle_0"):
        RobotProblem.from_urdf(arm, obstacles=ball, padding=0.06)
    with pytest.raises(InvalidInputError, match="padding"):
        RobotProblem.from_urdf(arm, padding=-1.0)


def test_obstacle_in_a_moving_frame_moves_with_it(arm: Path) -> None:
    # a ball fixed 0.3 m beyond the tool frame (0.8 m from the elbow): with the
    # elbow folded back (pi) it lands at 0.2 m on the upper bar
    ball = Sphere(0.05, (0.3, 0.0, 0.0))
    p = RobotProblem.from_urdf(arm, base_frame="tool", obstacles=[ball], start=[0.0, 0.0])
    assert p.states_free([[0.0, 0.0], [1.0, 1.0]]).all()
    ball_joint = p.collision_model.geometryObjects[-1].parentJoint
    assert ball_joint == p.model.getJointId("elbow")
    assert ("upper_0", "obstacle_0") in p.colliding_pairs([0.0, math.pi])
    assert ("upper_0", "obstacle_0") not in p.colliding_pairs([0.0, 2.0])


def test_srdf_disables_link_pairs_geometry_by_geometry() -> None:
    p = RobotProblem.from_robot_data("panda")
    names = [g.name for g in p.collision_model.geometryObjects]
    link = [p.model.frames[g.parentFrame].name for g in p.collision_model.geometryObjects]
    joint = [g.parentJoint for g in p.collision_model.geometryObjects]
    _, srdf, _ = robot_data_files("panda")
    off = {
        frozenset((el.split('link1="')[1].split('"')[0], el.split('link2="')[1].split('"')[0]))
        for el in srdf.read_text().split("<disable_collisions")[1:]
    }
    pairs = {(p_.first, p_.second) for p_ in p.collision_model.collisionPairs}
    expected = {
        (i, j)
        for i in range(len(names))
        for j in range(i + 1, len(names))
        if joint[i] != joint[j] and frozenset((link[i], link[j])) not in off
    }
    assert pairs == expected
    assert ("panda_link0_0", "panda_link7_0") in {(names[i], names[j]) for i, j in pairs}


def test_held_joints_take_the_srdf_pose() -> None:
    p = RobotProblem.from_robot_data("panda")
    assert p.dim == 7
    finger = p.model.joints[p.model.getJointId("panda_finger_joint1")].idx_q
    assert p.q_hold[finger] == pytest.approx(0.001)
    np.testing.assert_allclose(p.start[3], -2.35619)


def test_planners_time_path_and_torques_take_it(ur5: RobotProblem) -> None:
    p = ur5.with_query([0.0, -1.6, 1.2, 0.0, 0.0, 0.0], [1.4, -1.2, 1.0, 0.3, 0.0, 0.0])
    result = detumbler.BiFMTStar(samples=300, seed=0).plan(p)
    assert result.solved
    assert p.segments_free(result.path[:-1], result.path[1:]).all()
    traj = detumbler.time_path(result.path, timing="min-time", problem=p)
    # the URDF's velocity limits and the acceleration table bound it, and one is tight
    _, v, a = traj.sample(traj.grid())
    vr = np.abs(v).max(axis=0) / p.velocity_limits
    ar = np.abs(a).max(axis=0) / p.acceleration_limits
    assert max(vr.max(), ar.max()) == pytest.approx(1.0, rel=1e-3)
    np.testing.assert_array_equal(traj.velocity_limits, p.velocity_limits)
    check = detumbler.joint_torques(traj, p)
    # cross-check RNEA against M(q) a + h(q, v) from CRBA and nonLinearEffects
    data = p.model.createData()
    q, v, a = traj.sample(check.t[::40])
    for k, i in enumerate(range(0, check.t.size, 40)):
        qf, vf, af = p.to_full(q[k])[0], p.to_velocity(v[k])[0], p.to_velocity(a[k])[0]
        M = pin.crba(p.model, data, qf)
        M = np.triu(M) + np.triu(M, 1).T
        tau = M @ af + pin.nonLinearEffects(p.model, data, qf, vf)
        np.testing.assert_allclose(check.tau[i], tau[p.v_indices], atol=1e-9)
    assert check.within == bool(np.all(np.abs(check.tau) <= p.effort_limits))
    assert "shoulder_pan_joint" in check.report()


def test_trajectory_loads_take_a_robot_problem(ur5: RobotProblem) -> None:
    p = ur5.with_query([0.0, -1.6, 1.2, 0.0, 0.0, 0.0], [1.0, -1.2, 1.0, 0.3, 0.5, 0.0])
    traj = detumbler.time_path(np.array([p.start, p.goal]), timing="min-time", problem=p)
    loads = detumbler.trajectory_loads(traj, problem=p, times=np.linspace(0, traj.duration, 7))
    assert loads.tau.shape == loads.tau_floating.shape == (7, 6)
    np.testing.assert_allclose(loads.tau, detumbler.joint_torques(traj, p, times=loads.t).tau)
    gm = p.floating_model()
    gd = gm.createData()
    q, v, a = traj.sample(loads.t)
    Q, V, A = p.to_full(q), p.to_velocity(v), p.to_velocity(a)
    mass = sum(inertia.mass for inertia in gm.inertias)
    for i in range(loads.t.size):
        qf = np.r_[np.zeros(6), 1.0, Q[i]]
        # holding the base still: its force is the total mass times the COM acceleration
        pin.centerOfMass(gm, gd, qf, np.r_[np.zeros(6), V[i]], np.r_[np.zeros(6), A[i]])
        np.testing.assert_allclose(loads.platform_wrench[i, :3], mass * gd.acom[0], atol=1e-9)
        # free-floating: the base twist keeps the momentum at zero
        pin.computeCentroidalMomentum(gm, gd, qf, np.r_[loads.base_velocity[i], V[i]])
        np.testing.assert_allclose(gd.hg.vector, np.zeros(6), atol=1e-9)


def test_a_joint_without_urdf_limits_is_unbounded_in_time(arm: Path, tmp_path: Path) -> None:
    urdf = tmp_path / "nolimit.urdf"
    urdf.write_text(ARM.replace('<limit velocity="3" effort="5"/>', ""))
    p = RobotProblem.from_urdf(urdf, start=[-1.0, 0.0], goal=[1.0, 2.0])
    np.testing.assert_array_equal(p.velocity_limits, [1.5, math.inf])
    traj = detumbler.time_path([p.start, p.goal], timing="min-time", problem=p)
    _, v, a = traj.sample(traj.grid())
    assert np.abs(v[:, 0]).max() <= 1.5 * (1 + 1e-9)
    assert np.abs(a).max() == pytest.approx(DEFAULT_ACCELERATION)  # the acceleration bound binds


def test_paper_limits_stay_the_deployment_problems_defaults() -> None:
    problem = detumbler.DeploymentProblem.paper()
    path = np.array([problem.start, problem.goal])
    a = detumbler.time_path(path, timing="min-time", problem=problem)
    b = detumbler.time_path(path, 600.0, math.radians(0.5), math.radians(5.0), timing="min-time")
    assert a.duration == pytest.approx(b.duration, rel=1e-12)
    assert a.omega_max == pytest.approx(math.radians(0.5))


def test_ompl_planner_takes_it(ur5: RobotProblem) -> None:
    solver = pytest.importorskip("detumbler_ompl.solver")
    p = ur5.with_query([0.0, -1.6, 1.2, 0.0, 0.0, 0.0], [1.4, -1.2, 1.0, 0.3, 0.0, 0.0])
    result = solver.solve(p, "RRTConnect", seed=1, time_limit=5.0)
    assert result.solved
    assert p.segments_free(result.path[:-1], result.path[1:]).all()


# errors ----------------------------------------------------------------


def test_malformed_urdf(tmp_path: Path) -> None:
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(ModelError, match="not well-formed XML"):
        RobotProblem.from_urdf(bad)
    bad.write_text(ARM.replace('<parent link="upper"/>', '<parent link="uper"/>'))
    with pytest.raises(ModelError, match="'uper'.*links"):
        RobotProblem.from_urdf(bad)
    with pytest.raises(ModelError, match="URDF not found"):
        RobotProblem.from_urdf(tmp_path / "missing.urdf")


def test_mesh_not_found_names_uri_and_dirs(tmp_path: Path) -> None:
    urdf = tmp_path / "m.urdf"
    uri = "package://nowhere/meshes/link.stl"
    urdf.write_text(ARM.replace('<box size="0.2 0.2 0.2"/>', f'<mesh filename="{uri}"/>'))
    with pytest.raises(ModelError) as info:
        RobotProblem.from_urdf(urdf, package_dirs=[tmp_path / "pkgs"])
    assert uri in str(info.value) and str(tmp_path / "pkgs") in str(info.value)


def test_mesh_found_in_package_dir_and_mesh_obstacle(tmp_path: Path) -> None:
    urdf_src, _, share = robot_data_files("ur5")
    stl = share / "example-robot-data/robots/ur_description/meshes/ur5/collision/base.stl"
    (tmp_path / "pkg" / "meshes").mkdir(parents=True)
    (tmp_path / "pkg" / "meshes" / "base.stl").write_bytes(stl.read_bytes())
    urdf = tmp_path / "m.urdf"
    mesh = '<mesh filename="package://pkg/meshes/base.stl"/>'
    urdf.write_text(ARM.replace('<box size="0.2 0.2 0.2"/>', mesh))
    obstacle = Mesh(stl, (0.0, 0.7, 0.0))
    p = RobotProblem.from_urdf(urdf, package_dirs=[tmp_path], obstacles=[obstacle])
    assert p.states_free([[0.0, 0.0]])[0]
    assert not p.states_free([[math.pi / 2, 0.0]])[0]  # the upper bar through the mesh
    with pytest.raises(InvalidInputError, match="not found"):
        Mesh(tmp_path / "none.stl", (0.0, 0.0, 0.0))


def test_unknown_joint_lists_the_joints(arm: Path) -> None:
    with pytest.raises(InvalidInputError, match=r"unknown joint 'knee'.*shoulder.*elbow"):
        RobotProblem.from_urdf(arm, joints=["shoulder", "knee"])
    with pytest.raises(InvalidInputError, match="hold: unknown joint 'hip'"):
        RobotProblem.from_urdf(arm, joints=["shoulder"], hold={"hip": 0.0})
    with pytest.raises(InvalidInputError, match="unknown example-robot-data arm.*panda"):
        RobotProblem.from_robot_data("pandas")
    with pytest.raises(InvalidInputError, match="unknown base_frame 'flange'"):
        RobotProblem.from_urdf(arm, base_frame="flange", obstacles=[Sphere(0.1, (3.0, 0, 0))])


def test_start_goal_out_of_limits_or_in_collision(arm: Path) -> None:
    with pytest.raises(InvalidStateError, match=r"start violates the limits .*shoulder = 3"):
        RobotProblem.from_urdf(arm, start=[3.0, 0.0])
    wall = Box((0.1, 2.0, 0.5), (0.0, 0.6, 0.0))
    with pytest.raises(
        InvalidStateError, match="goal violates collision-free.*upper_0 - obstacle_0"
    ):
        RobotProblem.from_urdf(arm, obstacles=[wall], start=[-1.0, 0.0], goal=[1.5, 0.0])


def test_srdf_naming_unknown_links(arm: Path, tmp_path: Path) -> None:
    srdf = tmp_path / "planar.srdf"
    srdf.write_text(
        '<robot name="planar"><disable_collisions link1="base" link2="forearm" '
        'reason="Adjacent"/></robot>'
    )
    with pytest.raises(ModelError, match=r"unknown link\(s\) \['forearm'\].*'fore'"):
        RobotProblem.from_urdf(arm, srdf)
    srdf.write_text(
        '<robot name="planar">'
        '<disable_collisions link1="base" link2="fore" reason="Never"/></robot>'
    )
    p = RobotProblem.from_urdf(arm, srdf)
    objs = p.collision_model.geometryObjects
    names = {(objs[c.first].name, objs[c.second].name) for c in p.collision_model.collisionPairs}
    assert names == {("base_0", "upper_0"), ("upper_0", "fore_0")}


def test_platform_disturbance_on_a_robot_is_its_free_flyer_platforms_rotation(
    ur5: RobotProblem,
) -> None:
    import pinocchio as pin

    from detumbler.dynamics.generalized_jacobian import centroidal_base_jacobian
    from detumbler.planning.objectives import make_objective

    obj = make_objective("platform-disturbance", ur5, weight=math.inf)
    a = np.array([0.1, -1.2, 1.0, -0.5, 0.3, 0.0])
    b = np.array([0.6, -0.7, 0.4, -0.1, 0.9, 0.5])
    got = float(obj.disturbance(a[None], b[None])[0])
    # the other route: zero centroidal momentum (ccrba), integrated by the trapezoid rule
    model = ur5.floating_model()
    data = model.createData()
    q = np.asarray(pin.neutral(model))
    t = np.linspace(0.0, 1.0, 801)
    rates = []
    for s in t:
        q[7:] = ur5.to_full(a + s * (b - a))[0]
        Jw = centroidal_base_jacobian(model, data, q)[3:]
        rates.append(np.linalg.norm(Jw @ ur5.to_velocity(b - a)[0]))
    assert got == pytest.approx(np.trapezoid(rates, t), rel=1e-4)
    assert got > 1e-3  # the UR5's motion turns a free-floating base
