"""The controller's dynamics model (core/include/asv/dynamics.hpp, rigid_tree.hpp; docs/dynamics.md "Forces and the
ZMP in the controller") against Pinocchio: inverse dynamics and mass matrix of the ASV's tree (the model file loaded
from models/asv.urdf, and the same tree built through Pinocchio's API from models/generate.py's description) and of
random trees with every joint type the model uses, our numbers printed by build/bin/asv_dynamics_tool. Also: the
generated mass table is the generator's output."""

import importlib.util
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
from conftest import BUILD, REPO

TOOL = BUILD / "bin" / "asv_dynamics_tool"
MODELS = REPO / "models"
G = 9.80665
TOL = 1e-9  # relative, per sample: |ours - Pinocchio| / |Pinocchio| (2-norm of tau, Frobenius norm of M)


def load(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def tool(mode, text=""):
    if not TOOL.exists():
        pytest.fail(f"{TOOL} is missing: run ./asv build")
    r = subprocess.run([str(TOOL), mode], input=text, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout


def parse(out, nv):
    taus, ms = [], []
    for line in out.splitlines():
        head, *nums = line.split()
        vals = np.array([float(x) for x in nums])
        if head == "tau":
            assert vals.size == nv
            taus.append(vals)
        else:
            assert head == "M" and vals.size == nv * nv
            ms.append(vals.reshape(nv, nv))
    return taus, ms


def sample_line(pos, quat_xyzw, joints, v, a):
    return " ".join(repr(float(x)) for x in (*pos, *quat_xyzw, *joints, *v, *a)) + "\n"


def random_quaternion(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)  # x, y, z, w


def pin_reference(model, q, v, a):
    data = model.createData()
    tau = pin.rnea(model, data, q, v, a).copy()
    m = pin.crba(model, data, q).copy()
    m = np.triu(m) + np.triu(m, 1).T  # crba fills the upper triangle
    return tau, m


def rel(x, ref):
    return np.linalg.norm(x - ref) / max(np.linalg.norm(ref), 1e-300)


def test_mass_table_is_the_generators_output():
    gen = load("asv_dynamics_table", MODELS / "gen_dynamics_table.py")
    header = REPO / "core" / "include" / "asv" / "model_table.hpp"
    assert header.read_text() == gen.render(), "model_table.hpp is stale: run models/gen_dynamics_table.py"


# ------------------------------------------------------------------------------------------------ the ASV's tree
def asv_models():
    """Pinocchio's model of models/asv.urdf, and the same tree built through the API from the description."""
    urdf = pin.buildModelFromUrdf(str(MODELS / "asv.urdf"), pin.JointModelFreeFlyer())
    gen = load("asv_model_generate_dyn", MODELS / "generate.py")
    links, joints = gen.describe(0.20)
    by_name = {ln.name: ln for ln in links}
    api = pin.Model()
    frame = {"body": (0, pin.SE3.Identity())}  # link -> (Pinocchio joint, the link's placement in that joint)
    root = api.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    frame["body"] = (root, pin.SE3.Identity())

    def inertia(ln):
        return pin.Inertia(ln.mass, np.array(ln.com), np.diag(ln.inertia))

    api.appendBodyToJoint(root, inertia(by_name["body"]), pin.SE3.Identity())
    for j in joints:  # parents come first in describe()
        pj, off = frame[j.parent]
        place = off * pin.SE3(np.eye(3), np.array(j.origin, dtype=float))
        ln = by_name[j.child]
        if j.kind == "fixed":
            frame[j.child] = (pj, place)
            if ln.mass > 0:
                api.appendBodyToJoint(pj, inertia(ln), place)
            continue
        axis = np.array(j.axis, dtype=float)
        jm = pin.JointModelRevoluteUnaligned(axis) if j.kind == "revolute" else pin.JointModelPrismaticUnaligned(axis)
        jid = api.addJoint(pj, jm, place, j.name)
        frame[j.child] = (jid, pin.SE3.Identity())
        api.appendBodyToJoint(jid, inertia(ln), pin.SE3.Identity())
    for m in (urdf, api):
        m.gravity.linear = np.array([0.0, 0.0, -G])
    return urdf, api, joints


def test_asv_inverse_dynamics_and_mass_matrix_match_pinocchio():
    urdf, api, joints = asv_models()
    names = tool("names").split()
    moving = {j.name: j for j in joints if j.kind != "fixed"}
    # our velocity order: the links' joints in link order; the tool names the links, the table their joints
    link_joint = {j.child: j.name for j in joints}
    order = [link_joint[n] for n in names]
    assert sorted(order) == sorted(moving) and len(order) == 18
    nv = 24
    rng = np.random.default_rng(17)
    n = 1000
    # ranges: base x, y +-2 m, z 0.5..2.5 m, any attitude; joints within the model's limits (theta, s_v = 4 d1,
    # s_u = 5 d2); base velocity +-2 m/s, +-2 rad/s, joint rates +-2 /s; accelerations +-10 /s^2
    samples = []
    for _ in range(n):
        pos = np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(0.5, 2.5)])
        quat = random_quaternion(rng)
        qj = np.array([rng.uniform(*moving[name].limit) for name in order])
        v = rng.uniform(-2, 2, nv)
        a = rng.uniform(-10, 10, nv)
        samples.append((pos, quat, qj, v, a))
    taus, ms = parse(tool("asv", "".join(sample_line(*s) for s in samples)), nv)
    assert len(taus) == n
    worst = {"urdf_tau": 0.0, "urdf_m": 0.0, "api_tau": 0.0, "api_m": 0.0}
    for model, key in ((urdf, "urdf"), (api, "api")):
        # Pinocchio's indices of our joints
        iq = [model.idx_qs[model.getJointId(name)] for name in order]
        iv = [model.idx_vs[model.getJointId(name)] for name in order]
        perm = list(range(6)) + iv  # our velocity index -> Pinocchio's
        for (pos, quat, qj, v, a), tau, m in zip(samples, taus, ms):
            q = np.zeros(model.nq)
            q[:3], q[3:7] = pos, quat
            q[iq] = qj
            vp, ap = np.zeros(model.nv), np.zeros(model.nv)
            vp[perm], ap[perm] = v, a
            tau_ref, m_ref = pin_reference(model, q, vp, ap)
            worst[key + "_tau"] = max(worst[key + "_tau"], rel(tau, tau_ref[perm]))
            worst[key + "_m"] = max(worst[key + "_m"], rel(m, m_ref[np.ix_(perm, perm)]))
    print("worst relative differences over", n, "samples:", worst)
    assert max(worst.values()) < TOL, worst


# ------------------------------------------------------------------------------------------------- random trees
def random_tree(rng, n_links):
    """Links: (name, parent, kind, rotation, position, axis, mass, com, inertia 3x3); link 0 the floating base.
    Numbered depth first (a parent is on the path to the previous link), as Pinocchio's algorithms require."""
    links = []
    path = []  # the previous link and its ancestors
    for i in range(n_links):
        kind = "root" if i == 0 else rng.choice(["fixed", "revolute", "prismatic"], p=[0.2, 0.4, 0.4])
        parent = -1
        if i > 0:
            k = int(rng.integers(0, len(path)))
            parent = path[k]
            path = path[: k + 1]
        path.append(i)
        rot = pin.Quaternion(random_quaternion(rng)[[3, 0, 1, 2]]).normalized().toRotationMatrix()
        pos = rng.uniform(-1, 1, 3)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        mass = rng.uniform(0.1, 10.0)
        com = rng.uniform(-0.5, 0.5, 3)
        b = rng.normal(size=(3, 3))
        inertia = b @ b.T + 0.01 * np.eye(3)
        links.append((f"l{i}", parent, str(kind), rot, pos, axis, mass, com, inertia))
    return links


def tree_text(links):
    out = [f"links {len(links)}"]
    for name, parent, kind, rot, pos, axis, mass, com, ii in links:
        nums = [*pos, *rot.reshape(-1), *axis, mass, *com, ii[0, 0], ii[0, 1], ii[0, 2], ii[1, 1], ii[1, 2], ii[2, 2]]
        out.append(f"{name} {parent} {kind} " + " ".join(repr(float(x)) for x in nums))
    return "\n".join(out) + "\n"


def pin_tree(links):
    model = pin.Model()
    frame = {}
    for i, (name, parent, kind, rot, pos, axis, mass, com, ii) in enumerate(links):
        inertia = pin.Inertia(mass, com, ii)
        if i == 0:
            jid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), name)
            model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
            frame[i] = (jid, pin.SE3.Identity())
            continue
        pj, off = frame[parent]
        place = off * pin.SE3(rot, pos)
        if kind == "fixed":
            model.appendBodyToJoint(pj, inertia, place)
            frame[i] = (pj, place)
            continue
        jm = pin.JointModelRevoluteUnaligned(axis) if kind == "revolute" else pin.JointModelPrismaticUnaligned(axis)
        jid = model.addJoint(pj, jm, place, name)
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        frame[i] = (jid, pin.SE3.Identity())
    model.gravity.linear = np.array([0.0, 0.0, -G])
    return model


def test_random_trees_match_pinocchio():
    rng = np.random.default_rng(1987)
    worst_tau = worst_m = 0.0
    total = 0
    kinds = set()
    for _ in range(20):
        links = random_tree(rng, int(rng.integers(3, 13)))
        kinds |= {k for _, _, k, *_ in links}
        model = pin_tree(links)
        nj = sum(1 for _, _, k, *_ in links if k in ("revolute", "prismatic"))
        nv = 6 + nj
        assert model.nv == nv
        samples = []
        for _ in range(50):
            pos = rng.uniform(-2, 2, 3)
            quat = random_quaternion(rng)
            qj = rng.uniform(-np.pi, np.pi, nj)
            v, a = rng.uniform(-2, 2, nv), rng.uniform(-10, 10, nv)
            samples.append((pos, quat, qj, v, a))
        taus, ms = parse(tool("tree", tree_text(links) + "".join(sample_line(*s) for s in samples)), nv)
        assert len(taus) == len(samples)
        for (pos, quat, qj, v, a), tau, m in zip(samples, taus, ms):
            q = np.concatenate([pos, quat, qj])  # our joints are in Pinocchio's order: link order, one dof each
            tau_ref, m_ref = pin_reference(model, q, v, a)
            worst_tau = max(worst_tau, rel(tau, tau_ref))
            worst_m = max(worst_m, rel(m, m_ref))
            total += 1
    print(f"random trees: {total} samples, worst relative tau {worst_tau:.3g}, M {worst_m:.3g}")
    assert kinds == {"root", "fixed", "revolute", "prismatic"}
    assert total >= 1000
    assert worst_tau < TOL and worst_m < TOL


def test_tool_rejects_bad_input():
    r = subprocess.run([str(TOOL), "tree"], input="links 2\nl0 -1 root 0 0 0\n", capture_output=True, text=True)
    assert r.returncode == 2 and "28 fields expected" in r.stderr
    r = subprocess.run([str(TOOL), "asv"], input="1 2 3\n", capture_output=True, text=True)
    assert r.returncode == 2 and "3 numbers, 73 expected" in r.stderr
    r = subprocess.run([str(TOOL), "tree"], input="links 2\n" + "l0 -1 root" + " 0" * 25 + "\nl1 5 hinge" + " 0" * 25,
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2 and "kind 'hinge'" in r.stderr
