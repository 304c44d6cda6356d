"""Beacon-referenced cyclic CB pursuit for differential-drive robots: numpy only, Python >= 3.10.

Galloway and Dey, "Collective Motion under Beacon-referenced Cyclic Pursuit". Robot i steers by
the bearing of robot i+1, the bearing of the beacon and the rate at which the line of sight to
robot i+1 turns (estimated from two successive bearings); no range is needed:

    u_i = lam mu_b sin(kappa_ib - alpha_b) + (1 - lam) mu sin(kappa_i - alpha)
          + (1 - lam) psidot_i / nu_i,        (v, omega) = (nu_i, nu_i u_i),

and (v, omega) are scaled together until the speed and wheel limits hold, which keeps the
curvature omega / v (the Robotarium clips each wheel separately, which would bend it).

This file was written by beaconpursuit (robots/export.py); it imports nothing but numpy so that
it runs on the Robotarium testbed as it is. ``python beacon_controller.py`` checks it offline.
"""

import math

import numpy as np

# The designed parameters (filled in by the export; SI units, radians).
PARAMETERS = {}  # beaconpursuit:parameters
INITIAL_POSES = []  # beaconpursuit:initial_poses
ITERATIONS = 0  # beaconpursuit:iterations
DESIGN = {}  # beaconpursuit:design


def wrap(angle):
    """Angles wrapped to [-pi, pi)."""
    return np.mod(np.asarray(angle, dtype=float) + np.pi, 2.0 * np.pi) - np.pi


def _per_robot(value, n):
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"expected one value or {n} of them, got shape {arr.shape}")
    return arr


class BeaconPursuitController:
    """The sampled law for N robots, poses 3 x N in, commands 2 x N (v, omega) out."""

    def __init__(
        self,
        n,
        lam,
        mu,
        mu_b,
        alpha,
        alpha_b,
        speed,
        beacon=(0.0, 0.0),
        period=0.033,
        max_speed=None,
        max_turn_rate=None,
        max_wheel_speed=None,
        wheel_radius=None,
        axle_length=None,
        los_filter=0.0,
    ):
        self.n = int(n)
        if not 0.0 < float(lam) < 1.0:
            raise ValueError(f"lam must lie in (0, 1), got {lam!r}")
        if not float(period) > 0.0:
            raise ValueError(f"period must be > 0, got {period!r}")
        self.lam = float(lam)
        self.mu = _per_robot(mu, self.n)
        self.mu_b = _per_robot(mu_b, self.n)
        self.alpha = _per_robot(alpha, self.n)
        self.alpha_b = _per_robot(alpha_b, self.n)
        self.speed = _per_robot(speed, self.n)
        self.beacon = np.asarray(beacon, dtype=float).reshape(2)
        self.period = float(period)
        self.max_speed = max_speed
        self.max_turn_rate = max_turn_rate
        self.max_wheel_speed = max_wheel_speed
        self.wheel_radius = wheel_radius
        self.axle_length = axle_length
        self.los_filter = float(los_filter)
        self._kappa = None
        self._heading = None
        self._rate = np.zeros(self.n)
        self._moved = self.speed.copy()
        self.steps = 0
        self.saturated_steps = np.zeros(self.n, dtype=int)
        self.min_scale = np.ones(self.n)

    def bearings(self, poses, beacon=None):
        """Body-frame bearings of the neighbour and of the beacon, each (N,)."""
        p = np.asarray(poses, dtype=float)
        b = self.beacon if beacon is None else np.asarray(beacon, dtype=float)
        d = np.roll(p[:2], -1, axis=1) - p[:2]
        kappa = wrap(np.arctan2(d[1], d[0]) - p[2])
        kappa_b = wrap(np.arctan2(b[1] - p[1], b[0] - p[0]) - p[2])
        return kappa, kappa_b

    def saturate(self, v, omega):
        """Scale (v, omega) by one factor in (0, 1] so that every limit holds."""
        av, aw = np.abs(v), np.abs(omega)
        scale = np.ones(self.n)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            if self.max_speed is not None:
                scale = np.minimum(scale, np.where(av > 0, self.max_speed / av, np.inf))
            if self.max_turn_rate is not None:
                scale = np.minimum(scale, np.where(aw > 0, self.max_turn_rate / aw, np.inf))
            if self.max_wheel_speed is not None:
                rim = self.max_wheel_speed * self.wheel_radius
                need = av + 0.5 * self.axle_length * aw
                scale = np.minimum(scale, np.where(need > 0, rim / need, np.inf))
        return scale * v, scale * omega, scale

    def step(self, poses, beacon=None):
        """Commands (2, N) for the poses (3, N) read now; call once per period."""
        p = np.array(poses, dtype=float)
        kappa, kappa_b = self.bearings(p, beacon)
        if self._kappa is not None:
            turned = wrap(p[2] - self._heading)
            raw = (wrap(kappa - self._kappa) + turned) / self.period
            gain = self.period / (self.los_filter + self.period)
            self._rate = self._rate + gain * (raw - self._rate)
        self._kappa, self._heading = kappa, p[2].copy()
        lam = self.lam
        u = (
            lam * self.mu_b * np.sin(kappa_b - self.alpha_b)
            + (1.0 - lam) * self.mu * np.sin(kappa - self.alpha)
            + (1.0 - lam) * self._rate / self._moved
        )
        v, omega, scale = self.saturate(self.speed.copy(), self.speed * u)
        self._moved = np.where(v > 0, v, self.speed)
        self.steps += 1
        self.saturated_steps += scale < 1.0 - 1e-12
        self.min_scale = np.minimum(self.min_scale, scale)
        return np.vstack([v, omega])

    def summary(self):
        total = max(self.steps * self.n, 1)
        share = 100.0 * self.saturated_steps.sum() / total
        return (
            f"beacon pursuit: {self.steps} steps, limits active in {share:.1f}% of "
            f"robot-steps, smallest scale {float(self.min_scale.min()):.3g}"
        )


def unicycle_step(poses, dxu, dt):
    """Poses (3, N) after holding dxu (2, N) for dt: the exact arc."""
    p = np.asarray(poses, dtype=float)
    v, w = dxu[0], dxu[1]
    half = 0.5 * w * dt
    chord = v * dt * np.sinc(half / np.pi)
    mid = p[2] + half
    return np.vstack([p[0] + chord * np.cos(mid), p[1] + chord * np.sin(mid), wrap(p[2] + w * dt)])


def check(iterations=None):
    """Run the designed formation offline (numpy unicycles); return the worst radius error."""
    if not PARAMETERS:
        raise RuntimeError("PARAMETERS is empty: this is the template, not an exported file")
    ctl = BeaconPursuitController(**PARAMETERS)
    poses = np.array(INITIAL_POSES, dtype=float)
    steps = ITERATIONS if iterations is None else int(iterations)
    for _ in range(steps):
        poses = unicycle_step(poses, ctl.step(poses), ctl.period)
    radius = DESIGN["radius"]
    rho = np.hypot(poses[0] - ctl.beacon[0], poses[1] - ctl.beacon[1])
    return float(np.max(np.abs(rho / radius - 1.0))), ctl


if __name__ == "__main__":
    error, controller = check()
    print(
        f"radius {DESIGN['radius']:.4g} m, worst relative radius error after "
        f"{controller.steps} steps: {error:.3g}"
    )
    print(controller.summary())
    if not math.isfinite(error):
        raise SystemExit(1)
