#!/usr/bin/env python3
"""Step-time of the LSMS-L35 crane in MuJoCo, for comparison with the twin's step.

The crane (links, joints, points A-K, cables of the <lsms> extension) is read from
assets/lsms.urdf with xml.etree, turned into an MJCF string, and `mujoco.mj_step(m, d, nstep=N)`
is timed from a static equilibrium at the pose theta = (0, -0.5, -0.6) rad. See README.md.

    python3 tools/mujoco_compare/compare.py            # Markdown table
    python3 tools/mujoco_compare/compare.py --json     # and the figures as JSON on stdout
    python3 tools/mujoco_compare/compare.py --out f.json --mjcf-dir /tmp/mjcf
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

try:
    import mujoco
except ImportError:  # pragma: no cover - message for the reader
    sys.exit("mujoco is not installed: pip install mujoco")

REPO = Path(__file__).resolve().parents[2]
DEFAULT_URDF = REPO / "assets" / "lsms.urdf"

LUNAR_GRAVITY = 1.62  # m/s^2, the twin's LUNAR_GRAVITY
PAYLOAD_KG = 35.0  # the L35's rated lift, hung at K as in the twin
POSE = (0.0, -0.5, -0.6)  # waist, shoulder, elbow (rad)
JOINTS = ("waist", "shoulder", "elbow")
WAIST_DAMPING = 1.0e7  # N m s/rad (waist form "damping")
WAIST_KV = 1.0e7  # N m s/rad (waist form "velocity")
PERTURB_RAD = 2.0e-4  # shoulder and elbow offset of the stability probe (rad)


# --------------------------------------------------------------------------------------------
# Small rigid-body helpers (URDF conventions: rpy is fixed-axis roll, pitch, yaw: R = Rz Ry Rx)
# --------------------------------------------------------------------------------------------

def rpy_to_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def matrix_to_quat(r: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's branch choice)."""
    t = np.trace(r)
    if t > 0:
        s = 2.0 * math.sqrt(1.0 + t)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(1.0 + r[i, i] - r[j, j] - r[k, k], 1e-300))
        q = [0.0] * 4
        q[0] = (r[k, j] - r[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (r[j, i] + r[i, j]) / s
        q[1 + k] = (r[k, i] + r[i, k]) / s
    q = np.array(q)
    if q[0] < 0:
        q = -q
    return q / np.linalg.norm(q)


@dataclass
class Pose:
    """Rigid transform: x_parent = rot @ x_child + pos."""

    rot: np.ndarray = field(default_factory=lambda: np.eye(3))
    pos: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __matmul__(self, other: "Pose") -> "Pose":
        return Pose(self.rot @ other.rot, self.rot @ other.pos + self.pos)

    @staticmethod
    def from_xyz_rpy(xyz, rpy) -> "Pose":
        return Pose(rpy_to_matrix(rpy), np.asarray(xyz, dtype=float))


def fmt(v) -> str:
    return " ".join(f"{float(x):.12g}" for x in np.ravel(v))


# --------------------------------------------------------------------------------------------
# URDF (+ <lsms> extension) parsing
# --------------------------------------------------------------------------------------------

@dataclass
class Inertial:
    mass: float
    com: np.ndarray  # in the link frame
    inertia: np.ndarray  # 3x3 about the com, in the link frame


@dataclass
class Link:
    name: str
    inertial: Inertial | None
    cylinder_radius: float | None  # radius of a collision cylinder, if the link has one


@dataclass
class Joint:
    name: str
    kind: str
    parent: str
    child: str
    origin: Pose
    axis: np.ndarray
    lower: float | None
    upper: float | None


@dataclass
class Pulley:
    link: str
    contact: str
    radius: float  # 0 when the file gives none
    radius_source: str


@dataclass
class Cable:
    name: str
    spool: str
    ea: float
    damping: float
    pulleys: list[Pulley]
    attach: str


@dataclass
class Crane:
    links: dict[str, Link]
    joints: dict[str, Joint]
    cables: list[Cable]


def _floats(text: str | None, n: int, default: float = 0.0) -> list[float]:
    if text is None:
        return [default] * n
    vals = [float(t) for t in text.split()]
    if len(vals) != n:
        raise ValueError(f"expected {n} numbers, got {text!r}")
    return vals


def _origin(el) -> Pose:
    o = el.find("origin") if el is not None else None
    if o is None:
        return Pose()
    return Pose.from_xyz_rpy(_floats(o.get("xyz"), 3), _floats(o.get("rpy"), 3))


def _radius_attr(el) -> float | None:
    for key in ("radius", "pulley_radius"):
        if el.get(key) is not None:
            return float(el.get(key))
    return None


def parse_urdf(path: Path) -> Crane:
    root = ET.parse(path).getroot()
    links: dict[str, Link] = {}
    for el in root.findall("link"):
        inertial = None
        ie = el.find("inertial")
        if ie is not None:
            org = _origin(ie)
            mass = float(ie.find("mass").get("value"))
            a = ie.find("inertia").attrib
            ixx, ixy, ixz, iyy, iyz, izz = (float(a.get(k, 0.0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))
            i_frame = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
            # URDF gives the tensor in the inertial frame (rotated by the origin's rpy).
            inertial = Inertial(mass, org.pos, org.rot @ i_frame @ org.rot.T)
        radius = None
        for coll in el.findall("collision"):
            cyl = coll.find("geometry/cylinder")
            if cyl is not None:
                radius = float(cyl.get("radius"))
        links[el.get("name")] = Link(el.get("name"), inertial, radius)

    joints: dict[str, Joint] = {}
    for el in root.findall("joint"):
        lim = el.find("limit")
        ax = el.find("axis")
        axis = np.array(_floats(ax.get("xyz") if ax is not None else None, 3)) if ax is not None else np.array([1.0, 0, 0])
        joints[el.get("name")] = Joint(
            name=el.get("name"),
            kind=el.get("type"),
            parent=el.find("parent").get("link"),
            child=el.find("child").get("link"),
            origin=_origin(el),
            axis=axis / np.linalg.norm(axis),
            lower=float(lim.get("lower")) if lim is not None and lim.get("lower") is not None else None,
            upper=float(lim.get("upper")) if lim is not None and lim.get("upper") is not None else None,
        )

    cables: list[Cable] = []
    ext = root.find("lsms")
    if ext is None:
        raise ValueError(f"{path}: no <lsms> extension element")
    for ce in ext.findall("cable"):
        pulleys = []
        for pe in ce.findall("pulley"):
            name = pe.get("link")
            r, src = _radius_attr(pe), "<pulley> attribute"
            if r is None and links[name].cylinder_radius is not None:
                r, src = links[name].cylinder_radius, f"collision cylinder of {name}"
            if r is None:
                r, src = 0.0, "none in the file (point)"
            pulleys.append(Pulley(name, pe.get("contact", "always"), r, src))
        cables.append(Cable(
            name=ce.get("name"),
            spool=ce.get("spool"),
            ea=float(ce.get("ea")),
            damping=float(ce.get("damping")),
            pulleys=pulleys,
            attach=ce.find("attach").get("link"),
        ))
    return Crane(links, joints, cables)


# --------------------------------------------------------------------------------------------
# Kinematic tree: revolute joints make bodies, fixed joints fold their child into the parent body
# --------------------------------------------------------------------------------------------

@dataclass
class BodyNode:
    link: str  # the moving link that owns the body (or "base" for the world)
    joint: Joint | None
    pose_in_parent: Pose  # body frame in the parent body's frame
    children: list["BodyNode"] = field(default_factory=list)
    folded: dict[str, Pose] = field(default_factory=dict)  # link -> its frame in this body


def build_tree(crane: Crane, root_link: str = "base") -> BodyNode:
    by_parent: dict[str, list[Joint]] = {}
    for j in crane.joints.values():
        by_parent.setdefault(j.parent, []).append(j)

    def grow(node: BodyNode, link: str, link_in_body: Pose) -> None:
        node.folded[link] = link_in_body
        for j in by_parent.get(link, []):
            if j.kind == "fixed":
                if crane.links[j.child].inertial is not None:
                    raise NotImplementedError(f"fixed link {j.child} with mass is not folded here")
                grow(node, j.child, link_in_body @ j.origin)
            elif j.kind in ("revolute", "continuous"):
                child = BodyNode(j.child, j, link_in_body @ j.origin)
                node.children.append(child)
                grow(child, j.child, Pose())
            else:
                raise NotImplementedError(f"joint type {j.kind} ({j.name})")

    root = BodyNode(root_link, None, Pose())
    grow(root, root_link, Pose())
    return root


def find_body(node: BodyNode, link: str) -> BodyNode | None:
    if link in node.folded:
        return node
    for c in node.children:
        hit = find_body(c, link)
        if hit is not None:
            return hit
    return None


def merged_inertial(parts: list[tuple[float, np.ndarray, np.ndarray]]) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, com and inertia about the com of rigidly joined parts (mass, com, inertia about own com)."""
    mass = sum(p[0] for p in parts)
    com = sum(p[0] * p[1] for p in parts) / mass
    inertia = np.zeros((3, 3))
    for m, c, i in parts:
        r = c - com
        inertia += i + m * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    return mass, com, inertia


# --------------------------------------------------------------------------------------------
# MJCF
# --------------------------------------------------------------------------------------------

VARIANTS = {
    # name: pulleys modelled as wrap cylinders (the rest are point sites)
    "point": set(),
    "wrap_D": {"point_D"},
    "wrap_all": {"point_D", "point_F", "point_H", "point_I"},
}


@dataclass
class TendonSpec:
    l0: float  # rest length (m); the spring pulls only when longer
    stiffness: float  # N/m
    damping: float  # N s/m


def build_mjcf(crane: Crane, variant: str, timestep: float, integrator: str, waist: str,
               tendons: dict[str, TendonSpec] | None, sides: dict[str, np.ndarray] | None = None) -> str:
    """MJCF of the crane. `sides`: per wrapped pulley, the unit direction (pulley frame) of its sidesite."""
    tree = build_tree(crane)
    if VARIANTS[variant] and sides is None:
        sides = sheave_sides(crane)
    wrapped = VARIANTS[variant]
    kbody = find_body(tree, "point_K")
    k_pos = kbody.folded["point_K"].pos
    out: list[str] = []
    w = out.append

    w('<mujoco model="lsms_l35_compare">')
    w('  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>')
    # {G} is north-east-down: gravity points along +z of the base frame, as in the twin.
    w(f'  <option timestep="{timestep!r}" integrator="{integrator}" gravity="0 0 {LUNAR_GRAVITY!r}">')
    w('    <flag contact="disable"/>')
    w('  </option>')
    w('  <default><geom contype="0" conaffinity="0" group="1"/><site size="0.01"/></default>')
    w('  <worldbody>')

    def emit_sites(node: BodyNode, indent: str) -> None:
        for link, pose in node.folded.items():
            if not link.startswith("point_"):
                continue
            w(f'{indent}<site name="{link}" pos="{fmt(pose.pos)}" quat="{fmt(matrix_to_quat(pose.rot))}"/>')
            if link in wrapped:
                r = crane.links[link].cylinder_radius
                for c in crane.cables:
                    for p in c.pulleys:
                        if p.link == link:
                            r = p.radius
                if not r:
                    raise ValueError(f"{link}: no pulley radius in the URDF, cannot wrap")
                # The cylinder's axis is the point frame's z (the crane plane's normal). MuJoCo 4
                # wraps a cylinder only while the sidesite's direction lies within the wrapped arc,
                # so the sidesite goes where the pulley pushes the cable at POSE (see sheave_sides).
                side = pose.pos + pose.rot @ (2.0 * r * sides[link])
                w(f'{indent}<geom name="{link}_sheave" type="cylinder" size="{r!r} 0.0075" '
                  f'pos="{fmt(pose.pos)}" quat="{fmt(matrix_to_quat(pose.rot))}"/>')
                w(f'{indent}<site name="{link}_side" pos="{fmt(side)}"/>')

    def emit_body(node: BodyNode, indent: str) -> None:
        j = node.joint
        w(f'{indent}<body name="{node.link}" pos="{fmt(node.pose_in_parent.pos)}" '
          f'quat="{fmt(matrix_to_quat(node.pose_in_parent.rot))}">')
        inner = indent + "  "
        parts = [(crane.links[node.link].inertial.mass, crane.links[node.link].inertial.com,
                  crane.links[node.link].inertial.inertia)]
        if node is kbody:
            parts.append((PAYLOAD_KG, k_pos, np.zeros((3, 3))))  # point mass at K
        mass, com, inertia = merged_inertial(parts)
        full = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]
        w(f'{inner}<inertial pos="{fmt(com)}" mass="{mass!r}" fullinertia="{fmt(full)}"/>')
        extra = f' damping="{WAIST_DAMPING!r}"' if (j.name == "waist" and waist == "damping") else ""
        w(f'{inner}<joint name="{j.name}" type="hinge" axis="{fmt(j.axis)}" '
          f'range="{j.lower!r} {j.upper!r}"{extra}/>')
        emit_sites(node, inner)
        for c in node.children:
            emit_body(c, inner)
        w(f'{indent}</body>')

    emit_sites(tree, "    ")
    for c in tree.children:
        emit_body(c, "    ")
    w('  </worldbody>')

    w('  <tendon>')
    for c in crane.cables:
        spec = tendons[c.name] if tendons else None
        if spec:
            attrs = (f' stiffness="{spec.stiffness!r}" damping="{spec.damping!r}" '
                     f'springlength="0 {spec.l0!r}"')
        else:
            attrs = ""
        w(f'    <spatial name="cable_{c.name}" width="0.003"{attrs}>')
        w(f'      <site site="{c.spool}"/>')
        for p in c.pulleys:
            if p.link in wrapped:
                w(f'      <geom geom="{p.link}_sheave" sidesite="{p.link}_side"/>')
            else:
                w(f'      <site site="{p.link}"/>')
        w(f'      <site site="{c.attach}"/>')
        w('    </spatial>')
    w('  </tendon>')

    if waist == "velocity":
        w('  <actuator>')
        w(f'    <velocity name="waist_servo" joint="waist" kv="{WAIST_KV!r}"/>')
        w('  </actuator>')
    w('  <keyframe>')
    w(f'    <key name="pose" qpos="{fmt(POSE)}"/>')
    w('  </keyframe>')
    w('</mujoco>')
    return "\n".join(out) + "\n"


def sheave_sides(crane: Crane) -> dict[str, np.ndarray]:
    """For each pulley: the outward bisector of the point-pulley path at POSE, in the pulley's frame.

    That is the direction in which the pulley pushes its cable, the middle of the wrapped arc. The
    twin's rule, "the cable rides on the side away from the strut's root", is checked: the bisector
    must have a positive component along the strut (the pulley frame's +x).
    """
    m = mujoco.MjModel.from_xml_string(build_mjcf(crane, "point", 0.0025, "implicitfast", "damping", None))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    sides = {}
    for c in crane.cables:
        path = [c.spool] + [p.link for p in c.pulleys] + [c.attach]
        for k in range(1, len(path) - 1):
            here = d.site(path[k]).xpos
            u0 = d.site(path[k - 1]).xpos - here
            u1 = d.site(path[k + 1]).xpos - here
            out = -(u0 / np.linalg.norm(u0) + u1 / np.linalg.norm(u1))
            local = d.site(path[k]).xmat.reshape(3, 3).T @ out
            local[2] = 0.0
            local /= np.linalg.norm(local)
            if local[0] <= 0:
                raise ValueError(f"{path[k]}: at {POSE} the cable is not on the side away from the strut root")
            sides[path[k]] = local
    return sides


# --------------------------------------------------------------------------------------------
# Static equilibrium: rest lengths so that the crane hangs still at POSE
# --------------------------------------------------------------------------------------------

def static_tendons(crane: Crane, variant: str) -> tuple[dict[str, TendonSpec], dict]:
    """Tensions that balance gravity on shoulder and elbow at POSE, and the rest lengths that give them."""
    m = mujoco.MjModel.from_xml_string(build_mjcf(crane, variant, 0.0025, "implicitfast", "damping", None))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    dofs = [m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in ("shoulder", "elbow")]
    # dl/dq of each tendon. MuJoCo 4 keeps ten_J sparse with its pattern in the model; 3.x in the data.
    src = m if hasattr(m, "ten_J_rowadr") else d
    if hasattr(src, "ten_J_rowadr"):
        moment = np.zeros((m.ntendon, m.nv))
        for t in range(m.ntendon):
            adr, num = src.ten_J_rowadr[t], src.ten_J_rownnz[t]
            moment[t, src.ten_J_colind[adr:adr + num]] = d.ten_J[adr:adr + num]
    else:
        moment = np.array(d.ten_J, dtype=float).reshape(m.ntendon, m.nv)
    # At rest: qfrc_bias (= gravity) = qfrc_tendon = -moment^T T (a taut cable pulls: -T dl/dq).
    a = -moment[:, dofs].T
    tension = np.linalg.solve(a, d.qfrc_bias[dofs])
    specs, info = {}, {}
    for t, c in enumerate(crane.cables):
        length = float(d.ten_length[t])
        T = float(tension[t])
        if T <= 0:
            raise ValueError(f"cable {c.name}: static tension {T:.3f} N is not a pull at {POSE}")
        l0 = length * c.ea / (c.ea + T)
        specs[c.name] = TendonSpec(l0, c.ea / l0, c.damping / l0)
        info[c.name] = {"length_m": length, "tension_N": T, "l0_m": l0, "stiffness_N_per_m": c.ea / l0,
                        "damping_N_s_per_m": c.damping / l0, "wrap_points": int(d.ten_wrapnum[t])}
    return specs, info


# --------------------------------------------------------------------------------------------
# Timing and checks
# --------------------------------------------------------------------------------------------

def state_checks(m, d, specs: dict[str, TendonSpec], names: list[str]) -> dict:
    pose = np.array(POSE)
    dev = np.abs(d.qpos[:3] - pose)
    slack = [float(d.ten_length[i] - specs[n].l0) for i, n in enumerate(names)]
    lim_margin = min(min(d.qpos[j] - m.jnt_range[j, 0], m.jnt_range[j, 1] - d.qpos[j]) for j in range(m.njnt))
    return {"max_dev_deg": float(np.degrees(dev.max())), "min_stretch_m": min(slack),
            "min_limit_margin_deg": float(np.degrees(lim_margin)), "nefc": int(d.nefc),
            "finite": bool(np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel)))}


def run_case(crane: Crane, variant: str, specs: dict[str, TendonSpec], integrator: str, hz: float,
             waist: str, nstep: int, samples: int, mjcf_dir: Path | None) -> dict:
    xml = build_mjcf(crane, variant, 1.0 / hz, integrator, waist, specs)
    if mjcf_dir is not None:
        mjcf_dir.mkdir(parents=True, exist_ok=True)
        (mjcf_dir / f"lsms_{variant}_{integrator}_{int(hz)}hz_{waist}.xml").write_text(xml)
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    names = [c.name for c in crane.cables]
    case = {"variant": variant, "integrator": integrator, "hz": hz, "waist": waist,
            "nstep": nstep, "samples": samples}

    # Residual of the equilibrium at the start.
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    case["initial_max_abs_qacc"] = float(np.abs(d.qacc).max())

    # Monitored run (not timed): the whole trajectory, in chunks.
    mujoco.mj_resetDataKeyframe(m, d, 0)
    chunk = 50
    worst = {"max_dev_deg": 0.0, "min_stretch_m": math.inf, "min_limit_margin_deg": math.inf,
             "max_nefc": 0, "finite": True}
    for _ in range(nstep // chunk):
        mujoco.mj_step(m, d, nstep=chunk)
        s = state_checks(m, d, specs, names)
        worst["max_dev_deg"] = max(worst["max_dev_deg"], s["max_dev_deg"])
        worst["min_stretch_m"] = min(worst["min_stretch_m"], s["min_stretch_m"])
        worst["min_limit_margin_deg"] = min(worst["min_limit_margin_deg"], s["min_limit_margin_deg"])
        worst["max_nefc"] = max(worst["max_nefc"], s["nefc"])
        worst["finite"] = worst["finite"] and s["finite"]
    worst["bad_qacc_warnings"] = int(d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number)
    stable = (worst["finite"] and worst["bad_qacc_warnings"] == 0 and worst["max_dev_deg"] < 3.0
              and worst["min_stretch_m"] > 0 and worst["max_nefc"] == 0)
    case["trajectory"] = worst
    case["stable"] = bool(stable)

    # Perturbation probe (not timed): the static start excites nothing, so integrator stability is
    # seen here. Shoulder and elbow are moved by PERTURB_RAD; the ratio is the largest deviation over
    # the last tenth of the run to the initial one (< 1: the motion decays).
    mujoco.mj_resetDataKeyframe(m, d, 0)
    d.qpos[1] += PERTURB_RAD
    d.qpos[2] -= PERTURB_RAD
    tail, steps_done, peak, slack_min = [], 0, 0.0, math.inf
    while steps_done < nstep:
        mujoco.mj_step(m, d, nstep=chunk)
        steps_done += chunk
        s = state_checks(m, d, specs, names)
        dev = float(np.abs(d.qpos[:3] - np.array(POSE)).max()) if s["finite"] else math.inf
        peak = max(peak, dev)
        slack_min = min(slack_min, s["min_stretch_m"])
        if steps_done > 0.9 * nstep:
            tail.append(dev)
    ratio = max(tail) / PERTURB_RAD
    case["perturbed"] = {"offset_rad": PERTURB_RAD, "peak_dev_rad": peak, "tail_ratio": ratio,
                         "min_stretch_m": slack_min,
                         "bad_qacc_warnings": int(d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number),
                         "stable": bool(math.isfinite(ratio) and ratio < 1.0
                                        and d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0)}

    # Timed samples: each from the same near-static state, the C loop only.
    per_step, finals = [], []
    for _ in range(samples):
        mujoco.mj_resetDataKeyframe(m, d, 0)
        t0 = time.perf_counter_ns()
        mujoco.mj_step(m, d, nstep=nstep)
        t1 = time.perf_counter_ns()
        per_step.append((t1 - t0) / nstep / 1000.0)
        finals.append(state_checks(m, d, specs, names))
        finals[-1]["bad_qacc_warnings"] = int(d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number)
    case["us_per_step"] = per_step
    case["median_us"] = statistics.median(per_step)
    case["min_us"] = min(per_step)
    case["final"] = finals[-1]
    # The checks cover the monitored run and the final state of every timed sample. (MuJoCo resets
    # the data after a bad acceleration, so a final state alone can look fine after a divergence.)
    case["final_all_taut"] = bool(worst["min_stretch_m"] > 0 and all(f["min_stretch_m"] > 0 for f in finals))
    case["final_all_within_3deg"] = bool(worst["max_dev_deg"] < 3.0 and all(f["max_dev_deg"] < 3.0 for f in finals))
    case["final_no_limit"] = bool(stable and worst["max_nefc"] == 0 and worst["min_limit_margin_deg"] > 0
                                  and all(f["nefc"] == 0 and f["min_limit_margin_deg"] > 0 for f in finals))
    return case


def _finite(x):
    """JSON-safe copy: non-finite floats (a diverged run) become null."""
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--urdf", type=Path, default=DEFAULT_URDF)
    ap.add_argument("--nstep", type=int, default=20000, help="steps per timed sample")
    ap.add_argument("--samples", type=int, default=15)
    ap.add_argument("--waist", choices=("damping", "velocity"), default="damping",
                    help="waist held by joint damping (default) or a velocity actuator, ctrl 0")
    ap.add_argument("--variants", default=",".join(VARIANTS), help="comma list of " + ", ".join(VARIANTS))
    ap.add_argument("--cases", default="implicitfast@400,Euler@400,Euler@800",
                    help="comma list of INTEGRATOR@HZ")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON on stdout")
    ap.add_argument("--out", type=Path, help="write the figures as JSON to this file")
    ap.add_argument("--mjcf-dir", type=Path, help="write each generated MJCF here")
    args = ap.parse_args(argv)

    # MuJoCo's warnings (a diverged run) go to stderr, not to a MUJOCO_LOG.TXT in the working directory.
    mujoco.set_mju_user_warning(lambda msg: print(f"mujoco warning: {msg}", file=sys.stderr))
    crane = parse_urdf(args.urdf)
    for need in ("kingpost", "arm", "forearm", "point_K"):
        if need not in crane.links:
            raise SystemExit(f"{args.urdf}: no link {need}")
    for need in JOINTS:
        if need not in crane.joints:
            raise SystemExit(f"{args.urdf}: no joint {need}")
    report = {
        "mujoco_version": mujoco.__version__,
        "python": sys.version.split()[0],
        "urdf": str(args.urdf),
        "pose_rad": list(POSE),
        "payload_kg": PAYLOAD_KG,
        "gravity_m_s2": LUNAR_GRAVITY,
        "waist": args.waist,
        "loadavg_before": os.getloadavg(),
        "pulleys": {c.name: [{"link": p.link, "contact": p.contact, "radius_m": p.radius,
                              "radius_from": p.radius_source} for p in c.pulleys] for c in crane.cables},
        "statics": {},
        "cases": [],
    }
    log = sys.stderr if args.json else sys.stdout
    print(f"MuJoCo {mujoco.__version__}; pose {POSE} rad; payload {PAYLOAD_KG} kg at K; "
          f"g = {LUNAR_GRAVITY} m/s^2 (+z of the NED base frame); waist: {args.waist}", file=log)
    cases = [(c.split("@")[0], float(c.split("@")[1])) for c in args.cases.split(",")]
    for variant in args.variants.split(","):
        specs, info = static_tendons(crane, variant)
        report["statics"][variant] = info
        for n, i in info.items():
            print(f"  [{variant}] cable {n}: length {i['length_m']:.6f} m, static tension "
                  f"{i['tension_N']:.2f} N, l0 {i['l0_m']:.6f} m, k {i['stiffness_N_per_m']:.4g} N/m, "
                  f"c {i['damping_N_s_per_m']:.4g} N s/m", file=log)
        for integrator, hz in cases:
            case = run_case(crane, variant, specs, integrator, hz, args.waist, args.nstep, args.samples,
                            args.mjcf_dir)
            report["cases"].append(case)
            tr = case["trajectory"]
            print(f"  [{variant} {integrator}@{hz:g}] median {case['median_us']:.3f} us, min "
                  f"{case['min_us']:.3f} us; stable={case['stable']}; initial |qacc| "
                  f"{case['initial_max_abs_qacc']:.2e}; over the run: max dev {tr['max_dev_deg']:.2e} deg, "
                  f"min stretch {tr['min_stretch_m']:.3e} m, min limit margin "
                  f"{tr['min_limit_margin_deg']:.2f} deg, max nefc {tr['max_nefc']}, "
                  f"bad-qacc warnings {tr['bad_qacc_warnings']}; perturbed: tail/initial "
                  f"{case['perturbed']['tail_ratio']:.2e}, min stretch {case['perturbed']['min_stretch_m']:.3e} m",
                  file=log)
    report["loadavg_after"] = os.getloadavg()

    print("", file=log)
    print("| pulleys | integrator | rate | median µs/step | min µs/step | µs per simulated s (median) "
          "| static run stays put | taut | no limit | max dev (deg) | perturbed: decays (tail/initial) |", file=log)
    print("|---|---|---|---|---|---|---|---|---|---|---|", file=log)
    for c in report["cases"]:
        pt = c["perturbed"]
        print(f"| {c['variant']} | {c['integrator']} | {c['hz']:g} Hz | {c['median_us']:.3f} | {c['min_us']:.3f} | "
              f"{c['median_us'] * c['hz']:.0f} | "
              f"{'yes' if c['stable'] else 'NO'} | {'yes' if c['final_all_taut'] else 'NO'} | "
              f"{'yes' if c['final_no_limit'] else 'NO'} | {c['trajectory']['max_dev_deg']:.2e} | "
              f"{'yes' if pt['stable'] else 'NO'} ({pt['tail_ratio']:.1e}) |", file=log)

    text = json.dumps(_finite(report), indent=2, allow_nan=False)
    if args.out:
        args.out.write_text(text + "\n")
    if args.json:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
