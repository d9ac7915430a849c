#!/usr/bin/env python3
"""dmpkit's CartesianDMP against movement_primitives' CartesianDMP on the same pose demos.

    bench/run-pose-compare                 # builds the wheel into the venv, then runs this
    python bench/pose_compare.py [--budget S] [--markdown FILE]

Demonstrations (1 s at dt = 1 ms, 1001 samples; m = minimum jerk 0 -> 1 of s = t / 1 s):
  reach   position 0.3 m, 0.2 m, -0.4 m times m; orientation R0 * exp(m r1 / 2), a smooth
          turn of 2.4 rad about the fixed axis r1 = (1.2, -0.8, 1.9) (R0: 0.7 rad about
          (0.2, 1, -0.3))
  curve   a half circle of radius 0.2 m in x-y with a z bump of 0.1 m; orientation
          R0 * exp(1.8 m n(s) / 2) with the axis n(s) = (cos pi s, sin pi s, 0.6)/|...|
          turning with the path (a rotation about a moving axis)

Both libraries learn each demo at 10, 30 and 50 kernels per DOF with their defaults:
  dmpkit               CartesianDMP(n_basis, dt=0.001): global least squares, the
                       exact exponential step of the 6-DOF system (docs/MODEL.md §14)
  movement_primitives  CartesianDMP(execution_time=1, dt=0.001, n_weights_per_dim=n,
                       int_dt=0.001): its default step functions ("rk4-cython" for the
                       position, "cython" for the quaternion)
and reproduce it with open_loop() (the learned start, goal and duration).

Errors, on the demonstration's samples: position (Euclidean, m), orientation (the angle of
q_demo^-1 q_rep, rad), linear and angular velocity (m/s, rad/s) from central differences of
each library's positions and quaternions and of the demonstration, computed the same way
for all three (omega_k = rotation vector of q_{k+1} q_{k-1}^-1 over 2 dt). Times: medians of
repeated imitate(T, Y) and open_loop() calls, each timed alone, BLAS pinned to one thread.
"""

import argparse
import datetime
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
# compare.py pins the BLAS threads before numpy is imported and has the timing helpers
from compare import cpu_name, fmt, measure, ratio, source_revision  # noqa: E402

import numpy as np  # noqa: E402

import dmpkit  # noqa: E402

try:
    import movement_primitives
    from movement_primitives.dmp import CartesianDMP as MpCartesian

    MP_VERSION = getattr(movement_primitives, "__version__", "?")
except ImportError as e:  # pragma: no cover - reported in the output
    MpCartesian = None
    MP_VERSION = f"not installed ({e})"

DT = 0.001
DURATION = 1.0
KERNELS = (10, 30, 50)


# ---------------------------------------------------------------------------------------
# quaternions (w, x, y, z), arrays of shape (..., 4)


def qmul(a, b):
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def qconj(q):
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def from_rotation_vector(r):
    r = np.asarray(r, dtype=float)
    th = np.linalg.norm(r, axis=-1, keepdims=True)
    k = 0.5 * np.sinc(th / (2 * np.pi))  # sin(th/2)/th
    return np.concatenate([np.cos(0.5 * th), k * r], axis=-1)


def rotation_vector(q):
    """Rotation vectors (angle in [0, pi]) of unit quaternions."""
    q = np.where(q[..., :1] < 0, -q, q)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    ang = 2.0 * np.arctan2(s, q[..., :1])
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(s > 0, ang / np.where(s > 0, s, 1.0), 2.0)
    return k * v


def angle_between(a, b):
    """The angle of a^-1 b (rad, in [0, pi])."""
    return np.linalg.norm(rotation_vector(qmul(qconj(a), b)), axis=-1)


def continuous(q):
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    out = q.copy()
    for k in range(1, len(out)):
        if np.dot(out[k], out[k - 1]) < 0:
            out[k] = -out[k]
    return out


# ---------------------------------------------------------------------------------------
# demonstrations


def mj(s):
    return s**3 * (10 - 15 * s + 6 * s * s)


R0 = from_rotation_vector(0.7 * np.array([0.2, 1.0, -0.3]) / np.linalg.norm([0.2, 1.0, -0.3]))


def demo_reach():
    t = np.linspace(0.0, DURATION, int(round(DURATION / DT)) + 1)
    m = mj(t / DURATION)
    p = np.outer(m, [0.3, 0.2, -0.4])
    q = qmul(R0, from_rotation_vector(np.outer(m, [1.2, -0.8, 1.9])))
    return t, np.hstack([p, continuous(q)])


def demo_curve():
    t = np.linspace(0.0, DURATION, int(round(DURATION / DT)) + 1)
    s = t / DURATION
    m = mj(s)
    a = np.pi * m
    p = np.stack([0.2 * (1 - np.cos(a)), 0.2 * np.sin(a), 0.1 * np.sin(np.pi * s) ** 2], axis=1)
    n = np.stack([np.cos(np.pi * s), np.sin(np.pi * s), 0.6 * np.ones_like(s)], axis=1)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    q = qmul(R0, from_rotation_vector(1.8 * m[:, None] * n))
    return t, np.hstack([p, continuous(q)])


DEMOS = {"reach": demo_reach, "curve": demo_curve}


# ---------------------------------------------------------------------------------------
# the two libraries behind one interface: imitate(T, Y), open_loop() -> Y (P, 7)


class Dk:
    name = "dmpkit"

    def __init__(self, n):
        self.dmp = dmpkit.CartesianDMP(n, DT)
        self._joined = None  # imitate(T, Y) (True) or imitate(T, P, Q) (False)

    def imitate(self, T, Y):
        if self._joined is None:
            try:
                self.dmp.imitate(T, Y)
                self._joined = True
                return
            except TypeError:
                self._joined = False
        if self._joined:
            self.dmp.imitate(T, Y)
        else:
            self.dmp.imitate(T, Y[:, :3], Y[:, 3:])

    def open_loop(self):
        r = self.dmp.open_loop()
        if len(r) == 2:  # (T, Y (P, 7))
            return np.asarray(r[1])
        return np.hstack([r[1], r[2]])  # (T, P (P, 3), Q (P, 4), ...)


class Mp:
    name = "movement_primitives"

    def __init__(self, n):
        self.dmp = MpCartesian(execution_time=DURATION, dt=DT, n_weights_per_dim=n, int_dt=DT)

    def imitate(self, T, Y):
        self.dmp.imitate(T, Y)

    def open_loop(self):
        return np.asarray(self.dmp.open_loop()[1])


# ---------------------------------------------------------------------------------------
# errors


def velocities(Y):
    """Linear and angular velocity by central differences (one-sided at the ends)."""
    v = np.gradient(Y[:, :3], DT, axis=0)
    q = continuous(Y[:, 3:])
    w = np.empty((len(q), 3))
    w[1:-1] = rotation_vector(qmul(q[2:], qconj(q[:-2]))) / (2 * DT)
    w[0] = rotation_vector(qmul(q[1], qconj(q[0]))) / DT
    w[-1] = rotation_vector(qmul(q[-1], qconj(q[-2]))) / DT
    return v, w


def errors(demo, rep):
    n = min(len(demo), len(rep))
    d, r = demo[:n], rep[:n]
    dp = np.linalg.norm(r[:, :3] - d[:, :3], axis=1)
    da = angle_between(d[:, 3:] / np.linalg.norm(d[:, 3:], axis=1, keepdims=True),
                       r[:, 3:] / np.linalg.norm(r[:, 3:], axis=1, keepdims=True))
    vd, wd = velocities(d)
    vr, wr = velocities(r)
    dv = np.linalg.norm(vr - vd, axis=1)
    dw = np.linalg.norm(wr - wd, axis=1)
    rms = lambda e: float(np.sqrt(np.mean(e**2)))  # noqa: E731
    return dict(
        samples=n,
        length_demo=len(demo),
        length_rep=len(rep),
        pos_rmse=rms(dp),
        pos_max=float(dp.max()),
        ori_rmse=rms(da),
        ori_max=float(da.max()),
        vel_rmse=rms(dv),
        vel_max=float(dv.max()),
        angvel_rmse=rms(dw),
        angvel_max=float(dw.max()),
        norm_err=float(np.abs(np.linalg.norm(r[:, 3:], axis=1) - 1).max()),
    )


# ---------------------------------------------------------------------------------------


def run(budget):
    rows = []
    libs = [Dk] + ([Mp] if MpCartesian is not None else [])
    for demo_name, make in DEMOS.items():
        T, Y = make()
        for n in KERNELS:
            for cls in libs:
                lib = cls(n)
                lib.imitate(T, Y)
                rep = lib.open_loop()
                err = errors(Y, rep)
                t_imitate = measure(lambda: lib.imitate(T, Y), budget)
                lib.imitate(T, Y)
                t_open = measure(lib.open_loop, budget)
                rows.append(dict(demo=demo_name, n=n, lib=cls.name, imitate=t_imitate,
                                 open_loop=t_open, **err))
                print(
                    f"{demo_name:6s} n={n:2d} {cls.name:20s} pos {err['pos_rmse']:.2e}/"
                    f"{err['pos_max']:.2e} m  ori {err['ori_rmse']:.2e}/{err['ori_max']:.2e} rad  "
                    f"vel {err['vel_rmse']:.2e}  angvel {err['angvel_rmse']:.2e}  "
                    f"imitate {fmt(t_imitate[0])}  open_loop {fmt(t_open[0])}",
                    flush=True,
                )
    return rows


def environment():
    return dict(
        source=source_revision(),
        date=datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        python=sys.version.split()[0],
        numpy=np.__version__,
        dmpkit=dmpkit.__version__,
        movement_primitives=MP_VERSION,
        cpu=cpu_name(),
        cores=os.cpu_count(),
        load=" ".join(f"{v:.2f}" for v in os.getloadavg()),
    )


def markdown(rows, env, budget, seconds):
    def get(demo, n, lib):
        for r in rows:
            if r["demo"] == demo and r["n"] == n and r["lib"] == lib:
                return r
        return None

    out = [
        "# Pose DMPs: dmpkit against movement_primitives (generated)",
        "",
        "Generated by `bench/run-pose-compare` (bench/pose_compare.py; its docstring has the",
        "demonstrations and settings). Do not edit by hand.",
        "",
        f"- date {env['date']}, source {env['source']}, {env['cpu']}, {env['cores']} cores, "
        f"load average {env['load']} (start of the run)",
        f"- Python {env['python']}, numpy {env['numpy']}, dmpkit {env['dmpkit']}, "
        f"movement_primitives {env['movement_primitives']}",
        f"- budget {budget} s per timing, whole run {seconds:.0f} s",
        "",
        "## Reproduction errors (open_loop against the demonstration)",
        "",
        "Position and orientation RMSE / max; velocities RMSE (central differences of each",
        "output, the same way for both). **Bold**: the smaller of the two.",
        "",
        "| demo | kernels | library | position (m) | orientation (rad) | linear velocity (m/s) "
        "| angular velocity (rad/s) |",
        "|---|---:|---|---:|---:|---:|---:|",
    ]
    keys = [("pos_rmse", "pos_max"), ("ori_rmse", "ori_max"), ("vel_rmse", "vel_max"),
            ("angvel_rmse", "angvel_max")]
    for demo in DEMOS:
        for n in KERNELS:
            dk, mp = get(demo, n, "dmpkit"), get(demo, n, "movement_primitives")
            for r, other in ((dk, mp), (mp, dk)):
                if r is None:
                    continue
                cells = []
                for a, b in keys:
                    s = f"{r[a]:.2e} / {r[b]:.2e}"
                    if other is not None and r[a] < other[a]:
                        s = f"**{s}**"
                    cells.append(s)
                out.append(f"| {demo} | {n} | {r['lib']} | " + " | ".join(cells) + " |")
    out += [
        "",
        "## Times (medians; movement_primitives / dmpkit)",
        "",
        "| demo | kernels | dmpkit imitate | movement_primitives imitate | ratio "
        "| dmpkit open_loop | movement_primitives open_loop | ratio |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    ratios = dict(imitate=[], open_loop=[])
    for demo in DEMOS:
        for n in KERNELS:
            dk, mp = get(demo, n, "dmpkit"), get(demo, n, "movement_primitives")
            if dk is None or mp is None:
                continue
            cells = []
            for op in ("imitate", "open_loop"):
                x = mp[op][0] / dk[op][0]
                ratios[op].append(x)
                cells += [fmt(dk[op][0]), fmt(mp[op][0]), ratio(x)]
            out.append(f"| {demo} | {n} | " + " | ".join(cells) + " |")
    if ratios["imitate"]:
        out += [""]
        for op in ("imitate", "open_loop"):
            lo, hi = min(ratios[op]), max(ratios[op])
            met = "met" if lo >= 300 else "**not met**"
            out.append(f"- `{op}`: {ratio(lo)}–{ratio(hi)} (target ≥ 300×: {met})")
    worse = []
    for demo in DEMOS:
        for n in KERNELS:
            dk, mp = get(demo, n, "dmpkit"), get(demo, n, "movement_primitives")
            if dk is None or mp is None:
                continue
            for a, label in (("pos_rmse", "position"), ("ori_rmse", "orientation"),
                             ("vel_rmse", "linear velocity"), ("angvel_rmse", "angular velocity")):
                if dk[a] > mp[a]:
                    worse.append(f"{demo} n={n} {label} ({dk[a]:.2e} vs {mp[a]:.2e})")
    out += [
        "",
        "Where dmpkit's RMSE is larger: " + ("; ".join(worse) if worse else "nowhere") + ".",
        "",
        f"Unit norm of dmpkit's quaternions: largest | |q| − 1 | "
        f"{max(r['norm_err'] for r in rows if r['lib'] == 'dmpkit'):.1e}; movement_primitives' "
        + (f"{max(r['norm_err'] for r in rows if r['lib'] != 'dmpkit'):.1e}."
           if any(r["lib"] != "dmpkit" for r in rows) else "n/a."),
        "",
        "Samples compared: "
        + ", ".join(sorted({f"{r['lib']} {r['length_rep']} (demo {r['length_demo']})" for r in rows}))
        + ".",
        "",
    ]
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--budget", type=float, default=0.5, help="seconds per timing (default 0.5)")
    ap.add_argument("--markdown", help="write the results table here")
    a = ap.parse_args()
    env = environment()
    t0 = datetime.datetime.now()
    rows = run(a.budget)
    seconds = (datetime.datetime.now() - t0).total_seconds()
    text = markdown(rows, env, a.budget, seconds)
    if a.markdown:
        with open(a.markdown, "w") as f:
            f.write(text)
    else:
        print(text)


if __name__ == "__main__":
    main()
