"""A control law written in Python flying the twin: a joint-space PD law through the cable Jacobian
of the analytic model (the law of examples/custom_controller.rs), next to the paper's law.

    python python/examples/pd_law.py [waist|shoulder|elbow|all]
"""

import sys

import lsms


class JacobianPd:
    """u = theta_d_dot - Kp e - Kd e_dot, mapped to the motors by Eq. (13) and (18)."""

    def __init__(self, model, dt=1.0 / 400.0):
        self.m, self.dt, self.last_e = model, dt, None
        self.kp, self.kd = [1.25, 3.5, 3.5], [0.0, 0.05, 0.05]

    def reset(self):
        self.last_e = None

    def __call__(self, readings, theta_d, theta_d_dot):
        theta = list(readings.theta)
        e = [theta[i] - theta_d[i] for i in range(3)]
        e_dot = [0.0] * 3 if self.last_e is None else [
            (e[i] - self.last_e[i]) / self.dt for i in range(3)]
        self.last_e = e
        u = [theta_d_dot[i] - self.kp[i] * e[i] - self.kd[i] * e_dot[i] for i in range(3)]
        h, m = 1e-6, self.m
        ja = (m.cables(theta[1] + h, theta[2])[0] - m.cables(theta[1] - h, theta[2])[0]) / (2 * h)
        jb1 = (m.cables(theta[1] + h, theta[2])[1] - m.cables(theta[1] - h, theta[2])[1]) / (2 * h)
        jb2 = (m.cables(theta[1], theta[2] + h)[1] - m.cables(theta[1], theta[2] - h)[1]) / (2 * h)
        return (u[0] / m.i0, -(ja * u[1]) / (m.i_a * m.r_a),
                -(jb1 * u[1] + jb2 * u[2]) / (m.i_b * m.r_b))


test = sys.argv[1] if len(sys.argv) > 1 else "shoulder"
crane = lsms.Crane.load()
for name, law in [("Jacobian PD (Python)", JacobianPd(crane.analytic("hardware"))),
                  ("paper, Eq. 23/24/27", "paper")]:
    s = lsms.fly(law, test=test).stats
    print(f"{name:<22} max|e| {' '.join(f'{v:7.3f}' for v in s['max_deg'])} deg   "
          f"mean|e| {' '.join(f'{v:7.3f}' for v in s['mean_deg'])} deg")
