"""The model file (models/asv.urdf, models/asv.xml; docs/dynamics.md): written by models/generate.py, loads in
Pinocchio and MuJoCo, its foot map is the core's pantograph (forward_kinematics, through build/bin/asv_model_tool),
its masses sum to 2,700 kg."""

import importlib.util
import subprocess
import sys

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from conftest import BUILD, REPO

MODELS = REPO / "models"
TOOL = BUILD / "bin" / "asv_model_tool"


def load_generator():
    spec = importlib.util.spec_from_file_location("asv_model_generate", MODELS / "generate.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


def core(cmd, text=""):
    if not TOOL.exists():
        pytest.fail(f"{TOOL} is missing: run ./asv build")
    r = subprocess.run([str(TOOL), cmd], input=text, capture_output=True, text=True, timeout=60, check=True)
    return np.array([[float(x) for x in line.split()] for line in r.stdout.splitlines()])


@pytest.fixture(scope="module")
def random_joints():
    """200 random joint sets per leg within the core's joint limits over the full working volumes."""
    rng = np.random.default_rng(16)
    lim = core("limits")
    rows = []
    for leg, d1a, d1b, d2a, d2b, tha, thb in lim:
        for _ in range(200):
            rows.append((int(leg), rng.uniform(d1a, d1b), rng.uniform(d2a, d2b), rng.uniform(tha, thb)))
    text = "".join(f"{leg} {d1!r} {d2!r} {th!r}\n" for leg, d1, d2, th in rows)
    return rows, core("fk", text)


def test_committed_files_are_the_generators_output(tmp_path):
    gen = load_generator()
    u, m = gen.write(tmp_path, 0.20)
    assert u.read_text() == (MODELS / "asv.urdf").read_text(), "models/asv.urdf is stale: run models/generate.py"
    assert m.read_text() == (MODELS / "asv.xml").read_text(), "models/asv.xml is stale: run models/generate.py"


def test_generator_rejects_a_bad_fraction(tmp_path):
    gen = load_generator()
    assert gen.main(["--leg-mass-fraction", "1.5", "--out-dir", str(tmp_path)]) == 2


@pytest.mark.parametrize("fraction", [0.10, 0.20, 0.30])
def test_mass_and_split(tmp_path, fraction):
    gen = load_generator()
    u, m = gen.write(tmp_path, fraction)
    model = mujoco.MjModel.from_xml_path(str(m))
    assert model.body_mass.sum() == pytest.approx(2700.0, abs=1e-9)
    legs = sum(
        model.body_mass[model.body(f"leg{i}_{p}").id] for i in range(1, 7) for p in ("baseplate", "thigh", "shank")
    )
    assert legs == pytest.approx(2700.0 * fraction, abs=1e-9)
    # at least two bodies with mass per leg, and the whole vehicle's centre of mass on the body's z axis at the
    # zero joints up to the legs' own (x-symmetric) lumps
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    com = d.subtree_com[model.body("body").id]
    assert abs(com[1]) < 1e-9 and abs(com[0]) < 0.02
    pm = pin.buildModelFromUrdf(str(u))
    assert sum(i.mass for i in pm.inertias) == pytest.approx(2700.0, abs=1e-9)  # the root link is the base


def test_joint_ranges_contain_the_cores_limits():
    gen = load_generator()
    for leg, d1a, d1b, d2a, d2b, tha, thb in core("limits"):
        assert gen.D1_RANGE[0] < d1a and d1b < gen.D1_RANGE[1], leg
        assert gen.D2_RANGE[0] < d2a and d2b < gen.D2_RANGE[1], leg
        assert gen.THETA_RANGE[0] < tha and thb < gen.THETA_RANGE[1], leg


def test_urdf_feet_in_pinocchio_match_the_core(random_joints):
    rows, expected = random_joints
    model = pin.buildModelFromUrdf(str(MODELS / "asv.urdf"))
    data = model.createData()
    assert model.nq == 18
    worst = 0.0
    for (leg, d1, d2, th), want in zip(rows, expected):
        q = pin.neutral(model)
        q[model.joints[model.getJointId(f"leg{leg}_theta")].idx_q] = th
        q[model.joints[model.getJointId(f"leg{leg}_v")].idx_q] = 4.0 * d1
        q[model.joints[model.getJointId(f"leg{leg}_u")].idx_q] = 5.0 * d2
        pin.framesForwardKinematics(model, data, q)
        got = data.oMf[model.getFrameId(f"leg{leg}_foot")].translation
        worst = max(worst, float(np.abs(got - want).max()))
    assert worst < 1e-9, f"largest foot difference {worst:.3g} m"


@pytest.mark.parametrize("name", ["asv.xml", "asv.urdf"])
def test_mujoco_feet_match_the_core(random_joints, name):
    rows, expected = random_joints
    model = mujoco.MjModel.from_xml_path(str(MODELS / name))
    data = mujoco.MjData(model)
    free = name == "asv.xml"  # the MJCF's body is free (at 1.6 m, level, at the start); the URDF's is the base
    worst = 0.0
    for (leg, d1, d2, th), want in zip(rows, expected):
        data.qpos[:] = model.qpos0
        for j, v in ((f"leg{leg}_theta", th), (f"leg{leg}_v", 4.0 * d1), (f"leg{leg}_u", 5.0 * d2)):
            data.qpos[model.jnt_qposadr[model.joint(j).id]] = v
        if free:
            data.qpos[:7] = [0, 0, 0, 1, 0, 0, 0]  # the body frame at the origin: the foot in the body frame
        mujoco.mj_kinematics(model, data)
        got = data.xpos[model.body(f"leg{leg}_shank").id]  # the foot is the shank's origin
        if free:
            assert np.abs(data.site_xpos[model.site(f"foot{leg}").id] - got).max() == 0.0
        worst = max(worst, float(np.abs(got - want).max()))
    assert worst < 1e-9, f"{name}: largest foot difference {worst:.3g} m"
