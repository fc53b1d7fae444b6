"""The exported URDF against three loaders no one here wrote: Pinocchio's dynamics, yourdfpy's
kinematics and MuJoCo's model of it, and the workpiece mesh against the revolved profile's
volume. The URDF's physical additions (a small sphere's inertia on each point mass, the sensor
mount's mass: ``added_mass_matrix``) are added to polishbot's M(q) in the Pinocchio check.

Map (made explicit here, not taken from polishbot.io.urdf): URDF joints are relative, so
q_urdf = (d1, θ2, θ3 − θ2) = T⁻¹ q, and the URDF's efforts are the motor forces (F1, u2, u3).
The world is z up with base_link turned +90° about x, so polishbot's gravity (0, −g, 0) in
base_link is (0, 0, −g) in the world.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from polishbot.cli.main import main
from polishbot.io.urdf import added_mass_matrix, urdf_text
from polishbot.robot import RobotParams, forward_kinematics, inverse_dynamics, mass_matrix, motor_forces
from polishbot.sensing import ArrayGeometry, ArrayPose, sensor_poses

from ..robot.conftest import random_params, random_states

pin = pytest.importorskip("pinocchio")
yourdfpy = pytest.importorskip("yourdfpy")
trimesh = pytest.importorskip("trimesh")

#: q_abs = T q_rel
T = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 1.0]])


def _pin_indices(model: pin.Model) -> tuple[list[int], list[int]]:
    """Return the q and v indices of d1, theta2, theta3 in a Pinocchio model."""
    ids = [model.getJointId(n) for n in ("d1", "theta2", "theta3")]
    assert all(i < model.njoints for i in ids), "a joint is missing"
    return [model.joints[i].idx_q for i in ids], [model.joints[i].idx_v for i in ids]


def test_pinocchio_on_the_urdf_gives_polishbots_mass_matrix_and_inverse_dynamics(tmp_path: Path) -> None:
    rng = np.random.default_rng(15)
    worst_tau = worst_m = 0.0
    cases = 0
    for trial in range(12):
        p = random_params(rng).replace(c1=0.0, c2=0.0, c3=0.0)
        file = tmp_path / f"arm{trial}.urdf"
        file.write_text(urdf_text(p), encoding="utf-8")
        model = pin.buildModelFromUrdf(str(file))
        model.gravity.linear = np.array([0.0, 0.0, -p.g])
        data = model.createData()
        iq, iv = _pin_indices(model)
        q, qd, qdd = random_states(rng, 20)
        # The URDF's small spheres and the sensor mount's mass, added in polishbot's coordinates.
        added = added_mass_matrix(p)
        ours_tau = motor_forces(inverse_dynamics(p, q, qd, qdd) + qdd @ added.T)
        ours_m = mass_matrix(p, q) + added
        for k in range(len(q)):
            qp, vp, ap = pin.neutral(model), np.zeros(model.nv), np.zeros(model.nv)
            qp[iq] = np.linalg.solve(T, q[k])
            vp[iv] = np.linalg.solve(T, qd[k])
            ap[iv] = np.linalg.solve(T, qdd[k])
            tau = pin.rnea(model, data, qp, vp, ap)[iv]
            m = pin.crba(model, data, qp)
            m = np.triu(m) + np.triu(m, 1).T
            worst_tau = max(worst_tau, float(np.max(np.abs(tau - ours_tau[k]))))
            worst_m = max(worst_m, float(np.max(np.abs(m[np.ix_(iv, iv)] - T.T @ ours_m[k] @ T))))
            cases += 1
    assert cases == 240
    assert worst_tau <= 1e-9
    assert worst_m <= 1e-9


def test_the_urdf_default_gravity_is_polishbots_and_the_limits_are_the_params(tmp_path: Path) -> None:
    p = RobotParams()
    file = tmp_path / "arm.urdf"
    file.write_text(urdf_text(p), encoding="utf-8")
    model = pin.buildModelFromUrdf(str(file))
    data = model.createData()
    iq, iv = _pin_indices(model)
    q = np.array([0.4, 0.9, 1.7])
    qp = pin.neutral(model)
    qp[iq] = np.linalg.solve(T, q)
    g_pin = pin.computeGeneralizedGravity(model, data, qp)[iv]
    g_ours = motor_forces(inverse_dynamics(p.replace(c1=0, c2=0, c3=0), q, np.zeros(3), np.zeros(3)))
    np.testing.assert_allclose(g_pin, g_ours, atol=1e-9, rtol=0)
    np.testing.assert_allclose(model.lowerPositionLimit[iq[:2]], [p.d1_range[0], p.theta2_range[0]])
    np.testing.assert_allclose(model.upperPositionLimit[iq[:2]], [p.d1_range[1], p.theta2_range[1]])
    np.testing.assert_allclose(model.effortLimit[iv], [p.f1_max, p.tau2_max, p.tau3_max])
    np.testing.assert_allclose(model.velocityLimit[iv], [p.v1_max, p.w2_max, p.w3_max])
    # theta3's box holds every absolute wrist angle in range, whatever the forearm's angle.
    assert model.lowerPositionLimit[iq[2]] == pytest.approx(p.theta3_range[0] - p.theta2_range[1])
    assert model.upperPositionLimit[iq[2]] == pytest.approx(p.theta3_range[1] - p.theta2_range[0])


def _frame(u: yourdfpy.URDF, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Return a frame's origin (x, y) and x axis (x, y) in base_link, checking it stays in z = 0."""
    m = u.get_transform(name, "base_link")
    assert abs(m[2, 3]) < 1e-12 and abs(m[2, 0]) < 1e-12
    return m[:2, 3], m[:2, 0]


def test_yourdfpy_validates_the_export_and_its_fk_is_polishbots(tmp_path: Path) -> None:
    rng = np.random.default_rng(16)
    p = random_params(rng)
    geo = ArrayGeometry(a=0.07, l0=0.12, b=0.05, psi=math.radians(40.0), x1=0.09)
    file = tmp_path / "arm.urdf"
    assert main(["export", "urdf", str(file)]) == 0  # the CLI's file loads too
    file.write_text(urdf_text(p, geo), encoding="utf-8")
    u = yourdfpy.URDF.load(str(file))
    assert u.validate(), u.errors
    assert set(u.actuated_joint_names) == {"d1", "theta2", "theta3", "mount", "deputy"}
    for _ in range(30):
        d1 = rng.uniform(*p.d1_range)
        th2, th3 = rng.uniform(-0.3, 3.3, 2)
        phi = rng.uniform(-math.pi, math.pi)
        cfg = {"d1": d1, "theta2": th2, "theta3": th3 - th2, "mount": phi, "deputy": rng.uniform(-3, 3)}
        u.update_cfg(cfg)
        fk = forward_kinematics(p, np.array([d1, th2, th3]))
        origin, axis = _frame(u, "tool")
        np.testing.assert_allclose(origin, fk.tool_centre, atol=1e-12)
        np.testing.assert_allclose(axis, [math.cos(th3), math.sin(th3)], atol=1e-12)
        faces, axes = sensor_poses(geo, ArrayPose(d1 + p.l1, phi))
        for k in range(3):
            origin, axis = _frame(u, f"rangefinder_{k + 1}")
            np.testing.assert_allclose(origin, faces[k], atol=1e-12)
            np.testing.assert_allclose(axis, axes[k], atol=1e-12)
    # The deputy turns the workpiece about x: a point of the wall at angle 0 goes round the axis.
    u.update_cfg({"deputy": 0.5})
    m = u.get_transform("workpiece", "base_link")
    np.testing.assert_allclose(m[:3, :3] @ [0.0, 1.0, 0.0], [0.0, math.cos(0.5), math.sin(0.5)], atol=1e-12)


def test_the_workpiece_mesh_is_the_closed_revolved_drawing_normals_inward(tmp_path: Path) -> None:
    file = tmp_path / "cell.urdf"
    assert main(["export", "urdf", str(file), "--segments", "128"]) == 0
    mesh_file = tmp_path / "cell_workpiece.stl"
    assert "cell_workpiece.stl" in file.read_text(encoding="utf-8")
    u = yourdfpy.URDF.load(str(file), load_meshes=True)
    assert u.validate(), u.errors
    mesh = trimesh.load(mesh_file)
    assert mesh.is_watertight
    # The default shell: a cylinder of radius 313 mm and length 850 mm between two 2:1 heads
    # (half-ellipsoids of depth R/2): V = πR²L + (4/3)πR²(R/2). Inward normals: negative volume.
    r, length = 0.313, 0.850
    expected = math.pi * r * r * length + 4.0 / 3.0 * math.pi * r * r * (r / 2)
    assert mesh.volume < 0
    assert abs(-mesh.volume - expected) / expected < 0.01
    radius = np.hypot(mesh.vertices[:, 1], mesh.vertices[:, 2])
    assert radius.max() == pytest.approx(r, rel=1e-6)  # STL holds float32


def test_export_urdf_bad_input_is_one_line_exit_2_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cases: list[tuple[list[str], str]] = [
        (["export", "urdf", str(tmp_path / "missing" / "arm.urdf")], "not an existing folder"),
        (["export", "urdf", str(tmp_path)], "is a folder"),
    ]
    bad = tmp_path / "bad_robot.toml"
    bad.write_text("[robot]\nl2 = -0.28\n", encoding="utf-8")
    cases.append((["export", "urdf", str(tmp_path / "a.urdf"), "--params", str(bad)], "l2"))
    nan = tmp_path / "nan_robot.toml"
    nan.write_text("[robot]\nm2 = nan\n", encoding="utf-8")
    cases.append((["export", "urdf", str(tmp_path / "b.urdf"), "--params", str(nan)], "m2"))
    before = sorted(tmp_path.rglob("*"))
    for args, words in cases:
        assert main(args) == 2, args
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and words in err, err
    assert sorted(tmp_path.rglob("*")) == before
    # An existing file is kept unless --force.
    file = tmp_path / "arm.urdf"
    file.write_text("keep", encoding="utf-8")
    assert main(["export", "urdf", str(file)]) == 2
    assert "--force" in capsys.readouterr().err
    assert file.read_text(encoding="utf-8") == "keep"
    assert not (tmp_path / "arm_workpiece.stl").exists()
    assert main(["export", "urdf", str(file), "--force"]) == 0
    assert file.read_text(encoding="utf-8").startswith("<?xml")


def test_mujoco_loads_the_export_as_it_is_with_polishbots_joints_masses_and_tool(tmp_path: Path) -> None:
    """``polishbot export urdf`` then ``MjModel.from_xml_path`` on the file as written (the mesh
    beside it, no <mujoco> block): the URDF's joints with their ranges, its total mass, the
    deputy body's inertia about x intact, and the tool centre by MuJoCo's forward kinematics on
    polishbot's at random joint angles to 1e-9 m (base_link turned +90° about x: (x, y) in the
    arm's plane is (x, 0, y) in the world)."""
    mujoco = pytest.importorskip("mujoco")
    import xml.etree.ElementTree as ET

    file = tmp_path / "cell.urdf"
    assert main(["export", "urdf", str(file)]) == 0
    root = ET.parse(file).getroot()
    model = mujoco.MjModel.from_xml_path(str(file))
    data = mujoco.MjData(model)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(model.njnt)]
    assert names == ["d1", "theta2", "theta3", "mount", "deputy"]
    for j in root.iter("joint"):
        limit = j.find("limit")
        if j.get("type") in ("prismatic", "revolute"):
            assert limit is not None
            k = names.index(j.get("name"))
            np.testing.assert_allclose(
                model.jnt_range[k], [float(limit.get("lower")), float(limit.get("upper"))]
            )
    urdf_mass = sum(float(m.get("value")) for m in root.iter("mass"))
    assert float(model.body_mass.sum()) == pytest.approx(urdf_mass, rel=1e-12)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_forward(model, data)
    mujoco.mj_fullM(model, data, full)  # (MuJoCo 4's signature)
    assert full[names.index("deputy"), names.index("deputy")] == pytest.approx(5.0, rel=1e-12)
    p = RobotParams()
    rng = np.random.default_rng(34)
    wrist = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "wrist")
    for _ in range(50):
        q = np.array([rng.uniform(*p.d1_range), rng.uniform(*p.theta2_range), 0.0])
        q[2] = q[1] + rng.uniform(-1.0, 1.0)
        data.qpos[:] = 0.0
        data.qpos[:3] = np.linalg.solve(T, q)
        mujoco.mj_kinematics(model, data)
        # The tool's fixed joint is fused into the wrist by MuJoCo: its centre is l3 along x.
        tool = data.xpos[wrist] + data.xmat[wrist].reshape(3, 3) @ np.array([p.l3, 0.0, 0.0])
        x, y = forward_kinematics(p, q).tool_centre
        np.testing.assert_allclose(tool, [x, 0.0, y], atol=1e-9, rtol=0)
