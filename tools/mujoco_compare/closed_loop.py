#!/usr/bin/env python3
"""Closed-loop step error of MuJoCo on the twin's step-error sweep (crates/twin/src/step_study.rs).

The crane of assets/lsms.urdf in MuJoCo (compare.py's model, point pulleys) flies the 25 s sweep of
shoulder 0 -> -35 deg and elbow -10 -> -40 deg from rest (waist held at 0) under the paper's
controller (Eq. 23, 24, 27, Gains::PAPER), ported from crates/control/src/{law,cables,geometry,
transitions}.rs, at 400 Hz with zero-order hold, ideal motors and exact sensing. Each physics rate's
joint angles at the control ticks are compared with the same run at 32 kHz. See README.md.

    python3 tools/mujoco_compare/closed_loop.py --validate     # check the controller port against lsms
    python3 tools/mujoco_compare/closed_loop.py                # the table (implicitfast and Euler)
    python3 tools/mujoco_compare/closed_loop.py --json out.json --ticks-dir /tmp/ticks
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import compare  # noqa: E402  (the URDF reader and MJCF builder of the step-time comparison)

import mujoco  # noqa: E402

REPO = compare.REPO
LSMS = REPO / "target" / "release" / "lsms"

# The sweep of step_study.rs
DURATION = 25.0
CONTROL_HZ = 400.0
FROM_DEG = (0.0, -10.0)
TO_DEG = (-35.0, -40.0)
REFERENCE_HZ = 32000.0
KAPPA = (1.25, 3.50, 3.50)  # Gains::PAPER (law.rs), Eq. 53

SPOOL_OFFSET = 1.0  # m, spool slider site distance from the exit point A/B at q_s = 0
SPOOL_ARMATURE = 1.0e9  # kg: the spool slider does not yield to the cable within a step


# --------------------------------------------------------------------------------------------
# The controller's analytic point-pulley model (port of crates/control/src)
# --------------------------------------------------------------------------------------------

def r10(t1: float) -> np.ndarray:
    s, c = math.sin(t1), math.cos(t1)
    return np.array([[c, -s, 0.0], [0.0, 0.0, 1.0], [-s, -c, 0.0]])


def r21(t2: float) -> np.ndarray:
    s, c = math.sin(t2), math.cos(t2)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def angle_2pi(y: float, x: float) -> float:
    a = math.atan2(y, x)
    return a + 2 * math.pi if a < 0 else a


def wrap_pi(x: float) -> float:
    y = (x + math.pi) % (2 * math.pi) - math.pi
    return y + 2 * math.pi if y <= -math.pi else y


def law_of_cosines(d1, d2, angle):
    return math.sqrt(max(d1 * d1 + d2 * d2 - 2 * d1 * d2 * math.cos(angle), 0.0))


@dataclass
class Analytic:
    """AnalyticModel: points A-K (each in its link frame), d_XY, theta_Z, actuation, transitions."""

    p: dict  # name -> np.ndarray(3)
    s: dict  # d_xy, theta_z
    act: dict  # i0, i_a, i_b, r_a, r_b
    tr: dict  # theta1_star, theta2_star, theta2_star2

    @staticmethod
    def from_urdf(path: Path) -> "Analytic":
        root = ET.parse(path).getroot()
        fixed = {}
        for j in root.findall("joint"):
            if j.get("type") == "fixed":
                child = j.find("child").get("link")
                fixed[child] = np.array(compare._floats(j.find("origin").get("xyz"), 3))
        p = {k: fixed[f"point_{k.upper()}"] for k in "abcdefghijk"}
        ext = root.find("lsms")
        cab = {c.get("name"): c for c in ext.findall("cable")}
        act = {"i0": float(ext.find("waist").get("gear_ratio")),
               "i_a": float(cab["A"].get("gear_ratio")), "i_b": float(cab["B"].get("gear_ratio")),
               "r_a": float(cab["A"].get("spool_radius")), "r_b": float(cab["B"].get("spool_radius"))}
        v_ca, v_cb, v_gf = p["a"] - p["c"], p["b"] - p["c"], p["f"] - p["g"]
        n = np.linalg.norm
        s = {"d_ac": n(v_ca), "d_bc": n(v_cb), "d_cd": n(p["d"]), "d_ce": n(p["e"]), "d_cf": n(p["f"]),
             "d_fg": n(v_gf), "d_gh": n(p["h"]), "d_gi": n(p["i"]), "d_gj": n(p["j"]),
             "d_de": n(p["e"] - p["d"]), "d_hi": n(p["i"] - p["h"]), "d_ij": n(p["j"] - p["i"]),
             "theta_a": angle_2pi(v_ca[2], v_ca[0]), "theta_b": angle_2pi(v_cb[2], v_cb[0]),
             "theta_d": angle_2pi(p["d"][1], p["d"][0]), "theta_e": angle_2pi(p["e"][1], p["e"][0]),
             "theta_f1": angle_2pi(p["f"][1], p["f"][0]), "theta_f2": angle_2pi(-v_gf[1], v_gf[0]),
             "theta_h": angle_2pi(p["h"][1], p["h"][0]), "theta_i": angle_2pi(p["i"][1], p["i"][0]),
             "theta_j": angle_2pi(p["j"][1], p["j"][0])}
        return Analytic(p, s, act, transitions(p))

    # Eq. 3
    def alpha_a(self, t1): return 2 * math.pi - self.s["theta_a"] - self.s["theta_e"] - t1
    def alpha_b(self, t1): return 2 * math.pi - self.s["theta_a"] - self.s["theta_d"] - t1
    def gamma(self, t1): return 2 * math.pi - self.s["theta_b"] - self.s["theta_f1"] - t1
    def beta(self, t2, x): return 2 * math.pi - self.s[f"theta_{x}"] - self.s["theta_f2"] - t2

    def config_a(self, t1):
        return "a" if t1 >= self.tr["theta1_star"] else "b"

    def config_b(self, t2):
        if t2 >= self.tr["theta2_star"]:
            return "a"
        return "b" if t2 >= self.tr["theta2_star2"] else "c"

    def cable_a(self, t1, config=None):
        """(config, l_A, sin nu_A) of Table I / Eq. 36."""
        config = config or self.config_a(t1)
        s = self.s
        if config == "a":
            d_cx, angle, extra = s["d_ce"], self.alpha_a(t1), 0.0
        else:
            d_cx, angle, extra = s["d_cd"], self.alpha_b(t1), s["d_de"]
        seg = law_of_cosines(s["d_ac"], d_cx, angle)
        return config, seg + extra, d_cx * math.sin(angle) / seg

    def cable_b(self, t1, t2, config=None):
        """(config, l_B, sin nu_B, sin nu_F) of Table II / Eq. 36."""
        config = config or self.config_b(t2)
        s = self.s
        g = self.gamma(t1)
        l_bf = law_of_cosines(s["d_bc"], s["d_cf"], g)
        d_gx, angle, extra = {"a": (s["d_gj"], self.beta(t2, "j"), 0.0),
                              "b": (s["d_gi"], self.beta(t2, "i"), s["d_ij"]),
                              "c": (s["d_gh"], self.beta(t2, "h"), s["d_hi"] + s["d_ij"])}[config]
        seg = law_of_cosines(s["d_fg"], d_gx, angle)
        return config, l_bf + seg + extra, s["d_cf"] * math.sin(g) / l_bf, d_gx * math.sin(angle) / seg

    def grad(self, t1, t2):
        """dl/dtheta (shoulder, elbow) of cables A and B: -d sin nu (Eq. 36)."""
        _, _, sa = self.cable_a(t1)
        _, _, sb, sf = self.cable_b(t1, t2)
        return np.array([[-self.s["d_ac"] * sa, 0.0], [-self.s["d_bc"] * sb, -self.s["d_fg"] * sf]])


def transitions(p: dict) -> dict:
    """theta1*, theta2*, theta2** in closed form (Eq. 4-12), port of transitions.rs."""
    def solve(k, between):
        a, b, c = k
        r = math.hypot(a, b)
        ratio = c / r
        if abs(ratio) > 1:
            raise ValueError("no transition")
        base, half = math.atan2(b, a), math.acos(ratio)
        roots = [wrap_pi(base + half), wrap_pi(base - half)]
        ok = [between(t) > 0 for t in roots]
        if ok == [True, False]:
            return roots[0]
        if ok == [False, True]:
            return roots[1]
        raise ValueError(f"transition ambiguous or not between: {ok}")

    v_ac, v_de, v_cd = p["c"] - p["a"], p["e"] - p["d"], p["d"]
    kd = (v_ac[0] * v_de[1] + v_ac[2] * v_de[0], v_ac[0] * v_de[0] - v_ac[2] * v_de[1],
          -v_cd[0] * v_de[1] + v_cd[1] * v_de[0])

    def between_d(t1):
        v_ad = r10(t1).T @ (p["c"] - p["a"]) + p["d"]
        return float(v_ad @ (p["e"] - p["d"]))

    def forearm(pulley, nxt):
        v_fg, v_pq, v_gp = p["g"] - p["f"], nxt - pulley, pulley
        k = (v_fg[0] * v_pq[1] - v_fg[1] * v_pq[0], v_fg[0] * v_pq[0] + v_fg[1] * v_pq[1],
             -v_gp[0] * v_pq[1] + v_gp[1] * v_pq[0])

        def between(t2):
            v_fp = r21(t2).T @ (p["g"] - p["f"]) + pulley
            return float(v_fp @ (nxt - pulley))
        return k, between

    ki, bi = forearm(p["i"], p["j"])
    kh, bh = forearm(p["h"], p["i"])
    return {"theta1_star": solve(kd, between_d), "theta2_star": solve(ki, bi), "theta2_star2": solve(kh, bh)}


def command(model: Analytic, theta, theta_d, theta_d_dot, kappa=KAPPA):
    """Controller::command (law.rs), Cables::Point: omega_c = (omega_0c, omega_Ac, omega_Bc)."""
    e = [theta[j] - theta_d[j] for j in range(3)]
    u = [theta_d_dot[j] - kappa[j] * e[j] for j in range(3)]
    _, _, sa = model.cable_a(theta[1])
    _, _, sb, sf = model.cable_b(theta[1], theta[2])
    a, s = model.act, model.s
    return (u[0] / a["i0"],
            s["d_ac"] * sa * u[1] / (a["i_a"] * a["r_a"]),
            (s["d_bc"] * sb * u[1] + s["d_fg"] * sf * u[2]) / (a["i_b"] * a["r_b"]))


# --------------------------------------------------------------------------------------------
# The plant's pulley contact (the twin's rule for point pulleys, crates/twin/src/cable.rs)
# --------------------------------------------------------------------------------------------

def cross2(a, b):
    return a[0] * b[1] - a[1] * b[0]


class Contacts:
    """Optional point pulleys D (cable A) and H, I (cable B) in contact by geometry, as the twin's
    wrap model decides them for r = 0: a wrapped optional pulley needs a wrap angle >= 0 (the cable
    turns toward the pulley's side), an unwrapped one must be clear of the span that passes it (its
    centre on its own side of the span). The previous set is tried first, then the others by Hamming
    distance. Evaluated in the plane of {1} (D) and {2} (H, I), from the joint angles."""

    B_SETS = [(False, False), (False, True), (True, True), (True, False)]  # (H, I)

    def __init__(self, model: Analytic):
        self.p = model.p
        # The side of each pulley: the sign of the turn where the analytic model has it in contact.
        self.side = {}
        self.side["d"] = math.copysign(1.0, self._turn_d(math.radians(-38.0), 1.0))
        a1 = self._forearm_pts(math.radians(-44.0))
        self.side["h"] = math.copysign(1.0, cross2(a1["h"] - a1["f"], a1["i"] - a1["h"]))
        self.side["i"] = math.copysign(1.0, cross2(a1["i"] - a1["h"], a1["j"] - a1["i"]))
        self.d = False
        self.hi = (False, True)

    def _turn_d(self, t1, side):
        p = self.p
        a1 = r10(t1).T @ (p["a"] - p["c"])  # A in {1}
        return side * cross2(p["d"] - a1, p["e"] - p["d"])

    def _forearm_pts(self, t2):
        p = self.p
        return {"f": r21(t2).T @ (p["f"] - p["g"]), "h": p["h"], "i": p["i"], "j": p["j"]}

    def update(self, t1, t2):
        # D: wrapped iff the cable turns toward D's side (equivalently the straight span A-E cuts it).
        self.d = self._turn_d(t1, self.side["d"]) > 0.0
        pts = self._forearm_pts(t2)
        order = sorted(self.B_SETS, key=lambda s: (s[0] != self.hi[0]) + (s[1] != self.hi[1]))
        for cand in order:
            if self._valid(pts, cand):
                self.hi = cand
                break
        return self.d, self.hi

    def _valid(self, pts, cand):
        path = ["f"] + [x for x, on in zip("hi", cand) if on] + ["j"]
        for x, on in zip("hi", cand):
            if on:
                k = path.index(x)
                prev, nxt = pts[path[k - 1]], pts[path[k + 1]]
                if self.side[x] * cross2(pts[x] - prev, nxt - pts[x]) < 0.0:
                    return False
            else:
                # the span of the path that passes x: between the path points around x's slot
                before = [y for y in path if y == "f" or (y in "hi" and "hi".index(y) < "hi".index(x))][-1]
                after = [y for y in path if y == "j" or (y in "hi" and "hi".index(y) > "hi".index(x))][0]
                P, Q, c = pts[before], pts[after], pts[x]
                qp = Q - P
                tpar = float((c - P)[:2] @ qp[:2]) / float(qp[:2] @ qp[:2])
                if 0.0 <= tpar <= 1.0:
                    sigma = self.side[x] * cross2(qp, c - P)
                    if sigma < 0.0:
                        return False
        return True


# --------------------------------------------------------------------------------------------
# The MuJoCo plant: compare.py's crane, spools as prescribed sliders, one tendon per contact set
# --------------------------------------------------------------------------------------------

def tendon_paths():
    """Per cable: contact key -> via sites between the exit point and the attachment."""
    return {
        "A": {False: ["point_A", "point_E"], True: ["point_A", "point_D", "point_E"]},
        "B": {hi: ["point_B", "point_F"] + [x for x, on in zip(("point_H", "point_I"), hi) if on] + ["point_J"]
              for hi in Contacts.B_SETS},
    }


def build(crane, integrator: str, hz: float) -> str:
    """MJCF: compare.py's point-pulley crane (waist damped at 1e7), plus per cable a spool slider in
    the world (a site at SPOOL_OFFSET from the exit point, sliding away from it) and one spatial
    tendon per contact set, spool site -> exit point -> pulleys -> attachment."""
    xml = compare.build_mjcf(crane, "point", 1.0 / hz, integrator, "damping", None)
    root = ET.fromstring(xml)
    world = root.find("worldbody")
    # The exit points in the world at waist = 0 (kingpost frame = world frame there).
    kp = next(j for j in crane.joints.values() if j.child == "kingpost")
    assert np.allclose(kp.origin.pos, 0) and np.allclose(kp.origin.rot, np.eye(3))
    u = np.array([0.0, 0.0, -1.0])  # up ({G} is NED): in the crane plane, so no waist torque
    for c in crane.cables:
        jx = next(j for j in crane.joints.values() if j.child == c.spool)
        pos = jx.origin.pos + SPOOL_OFFSET * u
        b = ET.SubElement(world, "body", name=f"spool_{c.name}", pos=compare.fmt(pos), gravcomp="1")
        ET.SubElement(b, "inertial", pos="0 0 0", mass="1", diaginertia="1 1 1")
        ET.SubElement(b, "joint", name=f"spool_{c.name}", type="slide", axis=compare.fmt(u),
                      armature=repr(SPOOL_ARMATURE))
        ET.SubElement(b, "site", name=f"spool_{c.name}_S")
    ten = root.find("tendon")
    for t in list(ten):
        ten.remove(t)
    for cname, sets in tendon_paths().items():
        for key, sites in sets.items():
            sp = ET.SubElement(ten, "spatial", name=f"cable_{cname}_{tkey(key)}", width="0.003")
            ET.SubElement(sp, "site", site=f"spool_{cname}_S")
            for s in sites:
                ET.SubElement(sp, "site", site=s)
    key = root.find("keyframe")
    root.remove(key)
    return ET.tostring(root, encoding="unicode")


def tkey(key):
    if isinstance(key, bool):
        return "D" if key else "free"
    return "".join(x for x, on in zip("HI", key) if on) or "F"


def ten_moment(m, d):
    moment = np.zeros((m.ntendon, m.nv))
    src = m if hasattr(m, "ten_J_rowadr") else d
    if hasattr(src, "ten_J_rowadr"):
        for t in range(m.ntendon):
            adr, num = src.ten_J_rowadr[t], src.ten_J_rownnz[t]
            moment[t, src.ten_J_colind[adr:adr + num]] = d.ten_J[adr:adr + num]
    else:
        moment = np.array(d.ten_J, dtype=float).reshape(m.ntendon, m.nv)
    return moment


class Plant:
    def __init__(self, crane, model: Analytic, integrator: str, hz: float, spool: str,
                 ea_scale: float = 1.0, damping_scale: float = 1.0):
        self.crane, self.model, self.hz, self.h, self.spool = crane, model, hz, 1.0 / hz, spool
        self.m = mujoco.MjModel.from_xml_string(build(crane, integrator, hz))
        self.d = mujoco.MjData(self.m)
        m = self.m
        self.jq = {n: m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]
                   for n in ("waist", "shoulder", "elbow", "spool_A", "spool_B")}
        self.jv = {n: m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in self.jq}
        self.tid = {(c, key): mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, f"cable_{c}_{tkey(key)}")
                    for c, sets in tendon_paths().items() for key in sets}
        self.ea = {c.name: c.ea * ea_scale for c in crane.cables}
        self.damp = {c.name: c.damping * damping_scale for c in crane.cables}
        self.ir = {"A": model.act["i_a"] * model.act["r_a"], "B": model.act["i_b"] * model.act["r_b"]}
        self.contacts = Contacts(model)
        m.tendon_stiffness[:] = 0.0
        m.tendon_damping[:] = 0.0

    def active(self):
        return {"A": self.tid[("A", self.contacts.d)], "B": self.tid[("B", self.contacts.hi)]}

    def reset(self, theta):
        """At rest at theta, both cables at their static tensions (as the twin's set_pose)."""
        m, d = self.m, self.d
        mujoco.mj_resetData(m, d)
        for n, v in zip(("waist", "shoulder", "elbow"), theta):
            d.qpos[self.jq[n]] = v
        self.contacts.update(theta[1], theta[2])
        mujoco.mj_forward(m, d)
        act = self.active()
        dofs = [self.jv["shoulder"], self.jv["elbow"]]
        mom = ten_moment(m, d)
        a = -np.array([mom[act[c], dofs] for c in "AB"]).T
        tension = np.linalg.solve(a, d.qfrc_bias[dofs])
        self.l0, self.q_s, self.static_tension = {}, {"A": 0.0, "B": 0.0}, {}
        for k, c in enumerate("AB"):
            length = float(d.ten_length[act[c]]) - SPOOL_OFFSET
            self.l0[c] = length * self.ea[c] / (self.ea[c] + tension[k])
            self.static_tension[c] = float(tension[k])
            # total rest length of every tendon of the cable: offset + l0 (constant with the slider)
            for key in tendon_paths()[c]:
                m.tendon_lengthspring[self.tid[(c, key)]] = (0.0, SPOOL_OFFSET + self.l0[c])
        self.omega = (0.0, 0.0, 0.0)

    def theta(self):
        return (float(self.d.qpos[self.jq["waist"]]), float(self.d.qpos[self.jq["shoulder"]]),
                float(self.d.qpos[self.jq["elbow"]]))

    def step(self, omega):
        """One mj_step with the spools turning at omega (ideal motors); returns the mj_step wall time."""
        m, d = self.m, self.d
        th = self.theta()
        self.contacts.update(th[1], th[2])
        act = self.active()
        m.tendon_stiffness[:] = 0.0
        m.tendon_damping[:] = 0.0
        for k, c in enumerate("AB"):
            rate = omega[1 + k] * self.ir[c]  # l0 reeled in at this rate (Eq. 13)
            t = act[c]
            m.tendon_stiffness[t] = self.ea[c] / self.l0[c]
            m.tendon_damping[t] = self.damp[c] / self.l0[c]
            if self.spool == "slider":
                d.qpos[self.jq[f"spool_{c}"]] = self.q_s[c]
                d.qvel[self.jv[f"spool_{c}"]] = rate
            else:  # "springlength": the simpler form, damping then acts on l-dot, not l-dot - l0-dot
                for key in tendon_paths()[c]:
                    m.tendon_lengthspring[self.tid[(c, key)]] = (0.0, SPOOL_OFFSET + self.l0[c])
        t0 = time.perf_counter_ns()
        mujoco.mj_step(m, d)
        t1 = time.perf_counter_ns()
        for k, c in enumerate("AB"):
            rate = omega[1 + k] * self.ir[c]
            self.l0[c] -= rate * self.h
            if self.spool == "slider":
                self.q_s[c] += rate * self.h
        return t1 - t0

    def tensions_check(self):
        """At the state the last step started from: the cable tensions MuJoCo applied (from
        qfrc_passive on shoulder and elbow) and the twin's law max(0, EA/l0 s + c/l0 s-dot)."""
        m, d = self.m, self.d
        act = self.active()
        dofs = [self.jv["shoulder"], self.jv["elbow"]]
        mom = ten_moment(m, d)
        a = -np.array([mom[act[c], dofs] for c in "AB"]).T
        f_mj = np.linalg.solve(a, d.qfrc_passive[dofs])
        out = []
        for k, c in enumerate("AB"):
            t = act[c]
            stretch = d.ten_length[t] - m.tendon_lengthspring[t, 1]
            rate = d.ten_velocity[t]
            twin = max(0.0, m.tendon_stiffness[t] * stretch + m.tendon_damping[t] * rate) if stretch > 0 else 0.0
            out.append((float(f_mj[k]), float(twin)))
        return out


def sweep(plant: Plant, monitor=False):
    """step_study::sweep: theta at every control tick, the command from it (exact sensing), ZOH."""
    frm = [math.radians(x) for x in FROM_DEG]
    to = [math.radians(x) for x in TO_DEG]
    plant.reset((0.0, frm[0], frm[1]))
    hz = plant.hz
    sub = max(int(round(hz / CONTROL_HZ)), 1)
    n = int(round(DURATION * hz))
    rate = (0.0, (to[0] - frm[0]) / DURATION, (to[1] - frm[1]) / DURATION)
    ticks, omega = [], (0.0, 0.0, 0.0)
    mj_ns, tcheck, cfg = 0, [], []
    wall0 = time.perf_counter()
    for k in range(n):
        if k % sub == 0:
            t = k / hz
            th = plant.theta()
            ticks.append(th)
            omega = command(plant.model, th, (0.0, frm[0] + rate[1] * t, frm[1] + rate[2] * t), rate)
            if monitor and k > 0:
                tcheck.append(plant.tensions_check())
                cfg.append((plant.contacts.d, plant.contacts.hi))
        mj_ns += plant.step(omega)
    wall = time.perf_counter() - wall0
    info = {"mj_step_us": mj_ns / n / 1000.0, "loop_us": wall / n * 1e6, "steps": n,
            "warnings_badqacc": int(plant.d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number)}
    if monitor:
        tc = np.array(tcheck)  # (ticks, cable, [mujoco, twin law])
        info["tension_min_N"] = [float(tc[:, c, 0].min()) for c in range(2)]
        info["tension_max_abs_diff_N"] = [float(np.abs(tc[:, c, 0] - tc[:, c, 1]).max()) for c in range(2)]
        info["tension_max_N"] = [float(tc[:, c, 0].max()) for c in range(2)]
        sw = [i + 1 for i in range(len(cfg) - 1) if cfg[i] != cfg[i + 1]]
        info["contact_changes_at_s"] = [(i + 1) / CONTROL_HZ for i in sw]
    return np.array(ticks), info


def largest_difference(ticks, ref, skip=0):
    diff = np.abs(ticks[skip:] - ref[skip:])
    if not np.all(np.isfinite(diff)):
        return math.inf, -1
    i = int(np.argmax(diff.max(axis=1)))
    return float(diff[i].max()), i + skip


# --------------------------------------------------------------------------------------------
# Validation of the port against the Rust binaries
# --------------------------------------------------------------------------------------------

def run_lsms(*args) -> str:
    return subprocess.run([str(LSMS), *args], check=True, capture_output=True, text=True).stdout


def validate(model: Analytic, crane) -> dict:
    res = {}
    # 1. Transition angles (Table IV) and the derived parameters.
    tr = json.loads(run_lsms("transitions", "--json"))
    res["transitions_max_abs_diff_deg"] = max(
        abs(math.degrees(model.tr["theta1_star"]) - tr["theta1_star_deg"]),
        abs(math.degrees(model.tr["theta2_star"]) - tr["theta2_star_deg"]),
        abs(math.degrees(model.tr["theta2_star2"]) - tr["theta2_star2_deg"]))
    res["transitions_deg"] = {k: math.degrees(v) for k, v in model.tr.items()}
    g = json.loads(run_lsms("geometry", "--json"))
    diffs = []
    for k, v in g.items():
        if k in ("r_a_m", "r_b_m"):
            diffs.append(abs(model.act[k[:-2]] - v))
        elif k.endswith("_m"):
            diffs.append(abs(model.s[k[:-2]] - v))
        elif k.endswith("_deg"):
            diffs.append(abs(math.degrees(model.s[k[:-4]]) - v))
        elif k in model.act:
            diffs.append(abs(model.act[k] - v))
    res["geometry_max_abs_diff"] = max(diffs)
    # 2. l(theta) and configurations against `lsms sweep` (analytic columns, 1e-9 m printed), and the
    #    plant's contact rule against the twin's contacts (point pulleys).
    rows = []
    for t2 in (-10.0, -25.0, -40.0):
        rows += list(csv.DictReader(io.StringIO(run_lsms(
            "sweep", "--joint", "shoulder", "--from", "5", "--to", "-40", "--step", "0.25",
            "--theta2", str(t2), "--pulley-radius", "0", "--format", "csv"))))
    for t1 in (0.0, -20.0, -35.0):
        rows += list(csv.DictReader(io.StringIO(run_lsms(
            "sweep", "--joint", "elbow", "--from", "5", "--to", "-45", "--step", "0.25",
            "--theta1", str(t1), "--pulley-radius", "0", "--format", "csv"))))
    dl, cfg_bad, contact_bad, twin_dl = 0.0, 0, 0, 0.0
    contacts = Contacts(model)
    for r in rows:
        t1, t2 = math.radians(float(r["theta1_deg"])), math.radians(float(r["theta2_deg"]))
        ca, la, _ = model.cable_a(t1)
        cb, lb, _, _ = model.cable_b(t1, t2)
        dl = max(dl, abs(la - float(r["l_a_m"])), abs(lb - float(r["l_b_m"])))
        cfg_bad += (ca != r["config_a"]) + (cb != r["config_b"])
        d_on, (h_on, i_on) = contacts.update(t1, t2)
        contact_bad += (d_on != (r["contact_d"] == "1")) + (h_on != (r["contact_h"] == "1")) \
            + (i_on != (r["contact_i"] == "1"))
        twin_dl = max(twin_dl, abs(la - float(r["twin_l_a_m"])), abs(lb - float(r["twin_l_b_m"])))
    res["sweep_rows"] = len(rows)
    res["length_max_abs_diff_m"] = dl
    res["config_mismatches"] = cfg_bad
    res["plant_contact_mismatches_vs_twin"] = contact_bad
    res["analytic_vs_twin_length_max_abs_diff_m"] = twin_dl
    # 3. dl/dtheta: analytic -d sin nu against central differences of l(theta) (in a fixed
    #    configuration) and against MuJoCo's tendon Jacobian of the tendon of that contact set.
    plant = Plant(crane, model, "implicitfast", 400.0, "slider")
    fd_err, mj_err, mj_len = 0.0, 0.0, 0.0
    eps = 1e-6
    for t1d in np.arange(5.0, -40.0, -1.5):
        for t2d in np.arange(5.0, -45.0, -1.5):
            t1, t2 = math.radians(t1d), math.radians(t2d)
            gr = model.grad(t1, t2)
            ca, cb = model.config_a(t1), model.config_b(t2)
            fa = (model.cable_a(t1 + eps, ca)[1] - model.cable_a(t1 - eps, ca)[1]) / (2 * eps)
            fb1 = (model.cable_b(t1 + eps, t2, cb)[1] - model.cable_b(t1 - eps, t2, cb)[1]) / (2 * eps)
            fb2 = (model.cable_b(t1, t2 + eps, cb)[1] - model.cable_b(t1, t2 - eps, cb)[1]) / (2 * eps)
            fd_err = max(fd_err, abs(fa - gr[0, 0]), abs(fb1 - gr[1, 0]), abs(fb2 - gr[1, 1]))
            d = plant.d
            mujoco.mj_resetData(plant.m, d)
            d.qpos[plant.jq["shoulder"]], d.qpos[plant.jq["elbow"]] = t1, t2
            plant.contacts.update(t1, t2)
            mujoco.mj_forward(plant.m, d)
            act = plant.active()
            mom = ten_moment(plant.m, d)
            dofs = [plant.jv["shoulder"], plant.jv["elbow"]]
            mj_err = max(mj_err, float(np.abs(mom[act["A"], dofs] - gr[0]).max()),
                         float(np.abs(mom[act["B"], dofs] - gr[1]).max()))
            mj_len = max(mj_len, abs(d.ten_length[act["A"]] - SPOOL_OFFSET - model.cable_a(t1)[1]),
                         abs(d.ten_length[act["B"]] - SPOOL_OFFSET - model.cable_b(t1, t2)[1]))
    res["grad_vs_central_difference_max_abs_diff_m"] = fd_err
    res["grad_vs_mujoco_ten_J_max_abs_diff_m"] = mj_err
    res["length_vs_mujoco_ten_length_max_abs_diff_m"] = mj_len
    # 4. omega_c against the Rust controller's commands in a `lsms run` control-tick log (ideal
    #    profile, the same sweep as a trajectory file). The log prints theta to 1e-6 deg and
    #    omega_c to 1e-5 rad/s.
    path = Path(os.environ.get("TMPDIR", "/tmp")) / "closed_loop_validate"
    path.mkdir(parents=True, exist_ok=True)
    with open(path / "sweep.csv", "w") as f:
        f.write("t,theta0_deg,theta1_deg,theta2_deg\n")
        for k in range(2501):
            t = k * 0.01
            f.write(f"{t:.4f},0,{FROM_DEG[0] + (TO_DEG[0] - FROM_DEG[0]) * t / DURATION!r},"
                    f"{FROM_DEG[1] + (TO_DEG[1] - FROM_DEG[1]) * t / DURATION!r}\n")
    run_lsms("run", "--trajectory", str(path / "sweep.csv"), "--csv", str(path / "log.csv"), "--profile", "ideal")
    worst, worst_rel, n = 0.0, 0.0, 0
    with open(path / "log.csv") as f:
        for r in csv.DictReader(f):
            th = [math.radians(float(r[f"theta{j}_deg"])) for j in range(3)]
            td = [math.radians(float(r[f"theta_d{j}_deg"])) for j in range(3)]
            tdd = [math.radians(float(r[f"theta_d_dot{j}_deg_s"])) for j in range(3)]
            om = command(model, th, td, tdd)
            ref = (float(r["omega_c0"]), float(r["omega_ca"]), float(r["omega_cb"]))
            for a, b in zip(om, ref):
                worst = max(worst, abs(a - b))
                worst_rel = max(worst_rel, abs(a - b) / max(abs(b), 1e-3))
            n += 1
    res["omega_c_ticks_compared"] = n
    res["omega_c_max_abs_diff_rad_s"] = worst
    res["omega_c_max_rel_diff"] = worst_rel
    return res


def twin_ideal(crane, model: Analytic, integrators, hz: float, ticks_dir: Path | None = None) -> dict:
    """The twin's ideal profile (point pulleys, EA and damping x 100, ideal motors, exact sensing)
    flown by `lsms run --profile ideal --physics-hz HZ` on the sweep as a trajectory file, against
    MuJoCo with the same x 100 cables at the same rate: theta at the control ticks (the log prints
    theta to 1e-6 deg)."""
    path = Path(os.environ.get("TMPDIR", "/tmp")) / "closed_loop_twin_ideal"
    path.mkdir(parents=True, exist_ok=True)
    with open(path / "sweep.csv", "w") as f:
        f.write("t,theta0_deg,theta1_deg,theta2_deg\n")
        for k in range(2501):
            t = k * 0.01
            f.write(f"{t:.4f},0,{FROM_DEG[0] + (TO_DEG[0] - FROM_DEG[0]) * t / DURATION!r},"
                    f"{FROM_DEG[1] + (TO_DEG[1] - FROM_DEG[1]) * t / DURATION!r}\n")
    t0 = time.perf_counter()
    run_lsms("run", "--trajectory", str(path / "sweep.csv"), "--csv", str(path / "log.csv"),
             "--profile", "ideal", "--physics-hz", repr(hz))
    twin_wall = time.perf_counter() - t0
    with open(path / "log.csv") as f:
        rows = list(csv.DictReader(f))
    twin = np.radians([[float(r[f"theta{j}_deg"]) for j in range(3)] for r in rows])
    twin_t = np.array([float(r["t"]) for r in rows])
    res = {"hz": hz, "twin_ticks": len(rows), "twin_wall_s": twin_wall, "runs": []}
    frm, to = np.radians(FROM_DEG), np.radians(TO_DEG)
    for integ in integrators:
        plant = Plant(crane, model, integ, hz, "slider", ea_scale=100.0, damping_scale=100.0)
        ticks, info = sweep(plant, monitor=True)
        n = min(len(ticks), len(twin))
        assert np.allclose(twin_t[:n], np.arange(n) / CONTROL_HZ, atol=1e-9)
        err, at = largest_difference(ticks[:n], twin[:n], 0)
        settled, at1 = largest_difference(ticks[:n], twin[:n], int(CONTROL_HZ))
        t = np.arange(n) / CONTROL_HZ
        desired = np.stack([0 * t, frm[0] + (to[0] - frm[0]) * t / DURATION,
                            frm[1] + (to[1] - frm[1]) * t / DURATION], axis=1)
        e_mj, e_tw = ticks[:n] - desired, twin[:n] - desired
        if ticks_dir:
            ticks_dir.mkdir(parents=True, exist_ok=True)
            np.save(ticks_dir / f"ideal_twin_{int(hz)}.npy", twin[:n])
            np.save(ticks_dir / f"ideal_{integ}_{int(hz)}.npy", ticks[:n])
        windows = {f"after_{w}s_deg": math.degrees(largest_difference(ticks[:n], twin[:n], int(w * CONTROL_HZ))[0])
                   for w in (2, 5, 10)}
        res["runs"].append({**windows,
            "integrator": integ, "ticks_compared": n,
            "max_diff_deg": math.degrees(err), "at_s": at / CONTROL_HZ,
            "after_1s_deg": math.degrees(settled), "after_1s_at_s": at1 / CONTROL_HZ,
            "max_abs_tracking_error_deg_mujoco": np.degrees(np.abs(e_mj).max(axis=0)).tolist(),
            "max_abs_tracking_error_deg_twin": np.degrees(np.abs(e_tw).max(axis=0)).tolist(),
            "tracking_error_at_25s_deg_mujoco": np.degrees(e_mj[-1]).tolist(),
            "tracking_error_at_25s_deg_twin": np.degrees(e_tw[-1]).tolist(),
            **info})
    return res


def time_models(crane, model: Analytic, integrators, hz: float, nstep: int, samples: int) -> list:
    """mj_step(nstep=N) in MuJoCo's C loop, no Python between steps, from rest at the sweep's start:
    the closed-loop model (six tendons, two spool sliders; the active tendons' stiffness set, the
    spools still) and compare.py's point model (two tendons), alternately in the same minutes."""
    import statistics
    out = []
    frm = [math.radians(x) for x in FROM_DEG]
    for integ in integrators:
        plant = Plant(crane, model, integ, hz, "slider")
        plant.reset((0.0, frm[0], frm[1]))
        plant.step((0.0, 0.0, 0.0))  # sets the active tendons' stiffness and damping
        specs, _ = compare.static_tendons(crane, "point")
        cm = mujoco.MjModel.from_xml_string(compare.build_mjcf(crane, "point", 1.0 / hz, integ, "damping", specs))
        cd = mujoco.MjData(cm)
        qpos0, qvel0 = plant.d.qpos.copy(), plant.d.qvel.copy()
        t_cl, t_cmp = [], []
        for _ in range(samples):
            plant.d.qpos[:], plant.d.qvel[:] = qpos0, qvel0
            t0 = time.perf_counter_ns()
            mujoco.mj_step(plant.m, plant.d, nstep=nstep)
            t_cl.append((time.perf_counter_ns() - t0) / nstep / 1000.0)
            mujoco.mj_resetDataKeyframe(cm, cd, 0)
            t0 = time.perf_counter_ns()
            mujoco.mj_step(cm, cd, nstep=nstep)
            t_cmp.append((time.perf_counter_ns() - t0) / nstep / 1000.0)
        out.append({"integrator": integ, "hz": hz, "nstep": nstep, "samples": samples,
                    "closed_loop_model_median_us": statistics.median(t_cl), "closed_loop_model_min_us": min(t_cl),
                    "compare_point_model_median_us": statistics.median(t_cmp), "compare_point_model_min_us": min(t_cmp),
                    "loadavg": os.getloadavg()})
    return out


# --------------------------------------------------------------------------------------------

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--urdf", type=Path, default=compare.DEFAULT_URDF)
    ap.add_argument("--validate", action="store_true", help="only check the controller port against lsms")
    ap.add_argument("--integrators", default="implicitfast,Euler")
    ap.add_argument("--rates", default="400,800,1600,3200")
    ap.add_argument("--reference-hz", type=float, default=REFERENCE_HZ,
                    help="rate of the reference run (32 kHz as the twin's table)")
    ap.add_argument("--spool", choices=("slider", "springlength"), default="slider",
                    help="how the spools reel: a prescribed slider (damping on l-dot - l0-dot, as the "
                         "twin) or the tendon's springlength (damping on l-dot)")
    ap.add_argument("--twin-ideal", type=float, metavar="HZ",
                    help="only compare with the twin's ideal profile (cables x 100) at HZ, via lsms run")
    ap.add_argument("--time", action="store_true",
                    help="only time mj_step(nstep=20000) of the closed-loop model and of compare.py's at 400 Hz")
    ap.add_argument("--json", type=Path, help="write the figures as JSON to this file")
    ap.add_argument("--ticks-dir", type=Path, help="save each run's ticks (theta, rad) as .npy here")
    args = ap.parse_args(argv)
    mujoco.set_mju_user_warning(lambda msg: print(f"mujoco warning: {msg}", file=sys.stderr))

    crane = compare.parse_urdf(args.urdf)
    model = Analytic.from_urdf(args.urdf)
    if args.validate:
        print(json.dumps(validate(model, crane), indent=2, default=float))
        return 0
    if args.time:
        res = time_models(crane, model, args.integrators.split(","), 400.0, 20000, 15)
        for r in res:
            print(f"{r['integrator']} @ 400 Hz: closed-loop model median {r['closed_loop_model_median_us']:.2f} us "
                  f"(min {r['closed_loop_model_min_us']:.2f}), compare.py point model median "
                  f"{r['compare_point_model_median_us']:.2f} us (min {r['compare_point_model_min_us']:.2f}); "
                  f"load {r['loadavg']}")
        if args.json:
            args.json.write_text(json.dumps(res, indent=2) + "\n")
        return 0
    if args.twin_ideal:
        res = twin_ideal(crane, model, args.integrators.split(","), args.twin_ideal, args.ticks_dir)
        text = json.dumps(compare._finite(res), indent=2, default=float)
        print(text)
        if args.json:
            args.json.write_text(text + "\n")
        return 0

    report = {"mujoco_version": mujoco.__version__, "spool": args.spool, "loadavg_before": os.getloadavg(),
              "runs": []}
    rates = [float(x) for x in args.rates.split(",")]
    for integ in args.integrators.split(","):
        plant = Plant(crane, model, integ, args.reference_hz, args.spool)
        ref, info = sweep(plant, monitor=True)
        print(f"{integ} @ {args.reference_hz:g} Hz (reference): {info}", flush=True)
        report["runs"].append({"integrator": integ, "hz": args.reference_hz, "reference": True, **info,
                               "static_tension_N": plant.static_tension})
        if args.ticks_dir:
            args.ticks_dir.mkdir(parents=True, exist_ok=True)
            np.save(args.ticks_dir / f"{integ}_{int(args.reference_hz)}.npy", ref)
        for hz in rates:
            plant = Plant(crane, model, integ, hz, args.spool)
            ticks, info = sweep(plant, monitor=True)
            if args.ticks_dir:
                np.save(args.ticks_dir / f"{integ}_{int(hz)}.npy", ticks)
            err, at = largest_difference(ticks, ref, 0)
            settled, at1 = largest_difference(ticks, ref, int(CONTROL_HZ))
            row = {"integrator": integ, "hz": hz, "max_err_deg": math.degrees(err), "at_s": at / CONTROL_HZ,
                   "after_1s_deg": math.degrees(settled), "after_1s_at_s": at1 / CONTROL_HZ,
                   **{f"after_{w}s_deg": math.degrees(largest_difference(ticks, ref, int(w * CONTROL_HZ))[0])
                      for w in (2, 5, 10)}, **info}
            report["runs"].append(row)
            print(f"{integ} @ {hz:g} Hz: max {row['max_err_deg']:.3e} deg at {row['at_s']:.3f} s, after 1 s "
                  f"{row['after_1s_deg']:.3e} deg at {row['after_1s_at_s']:.3f} s; {info}", flush=True)
    report["loadavg_after"] = os.getloadavg()
    print(f"\n| integrator | physics rate | max |θ − θ_ref| (deg) | at t (s) | after t = 1 s (deg) | at t (s) "
          f"| after 2 s | after 5 s | after 10 s | mj_step µs/step (in the loop) | loop µs/step (Python) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in report["runs"]:
        if r.get("reference"):
            continue
        print(f"| {r['integrator']} | {r['hz']:g} Hz | {r['max_err_deg']:.3e} | {r['at_s']:.3f} | "
              f"{r['after_1s_deg']:.3e} | {r['after_1s_at_s']:.3f} | {r['after_2s_deg']:.3e} | "
              f"{r['after_5s_deg']:.2e} | {r['after_10s_deg']:.2e} | {r['mj_step_us']:.2f} | {r['loop_us']:.1f} |")
    if args.json:
        args.json.write_text(json.dumps(compare._finite(report), indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
