"""Subject-specific MTG parameters from measured joint torques (identification).

Walking needs well under maximal torque, so a trial's inverse-dynamics torques bound
each MTG's capacity from below; they do not measure it. The gait fit
(``mode="envelope"``) is therefore the *least change* of a prior table (thesis Table 3):
the parameters nearest to the prior, in units of their inter-subject spread, for which
the MTG pulling in the direction of each identification frame's torque produces it at
an activation of at most ``a_max`` (headroom, default 0.9)::

    min_z   sum_i z_i^2 + w_slack * sum_f s_f^2          x_i = x0_i + spread_i * z_i
    s.t.    |tau_f| <= a_max * tau0 * fA(theta_f; h, p) * fV(theta_dot_f; qdot_max)
                       + s_f * tau0_prior,   s_f >= 0,   x_i in its range

over each MTG's ``tau0`` (N m), ``h`` (rad), ``p`` (rad^2) and ``qdot_max`` (rad/s),
each only where the ranges file (``tables/ranges/<name>.json``) gives it a range: a
parameter without one keeps its prior value, so every fitted value is inside a stated
range. ``k`` stays at the prior's 1: ``tau0 * fA`` depends on ``tau0 k`` and
``tau0 / p`` only, so k is not identifiable apart from tau0. Only the MTG pulling in
the torque's direction is asked to produce it (no co-contraction), passive elements
and damping are left out (as in the tracking OCP's cost B, whose rule keeps them off),
and frames the ranges cannot cover are left to the slack and reported. Why a fit of
capacity envelopes rather than parameters as OCP variables: it needs no dynamics, has
a few dozen unknowns, solves in well under a second, and its answer (which MTG was
too weak where) can be read off; the tracking OCP then tests it on other data.

``mode="maximal"`` is for maximal efforts (dynamometry, activation 1 at every sample):
least squares of ``a_max * capacity`` to ``|tau|`` plus the same prior term; it
recovers the parameters of synthetic dynamometry (tested).

With ``share_sides`` (default) a joint's right and left MTGs share one parameter set,
so one leg's data (or one stretch of a trial) can be tested on the other.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from dataclasses import dataclass, field

import numpy as np

from .curves import active_torque_angle, force_velocity
from .params import HAT2D, TABLE_DIR, MTGSet, load_table, resolve_json
from .torque import MTGOptions, per_unit_torque

#: Parameters the identification can fit (where a range allows).
FITTABLE = ("tau0", "h", "p", "qdot_max")
KINDS = ("flexor", "extensor")
RANGE_DIR = os.path.join(TABLE_DIR, "ranges")


def joint_group(joint: str) -> str:
    """A joint's name without its side: ``hip_flexion_r`` -> ``hip_flexion``."""
    return joint[:-2] if joint.endswith(("_r", "_l")) else joint


# ------------------------------------------------------------------------------ samples
@dataclass(frozen=True)
class TorqueSamples:
    """Joint states and torques, one row per frame, in flexion angles.

    Attributes:
        joint_names: the columns (joints of an MTG table).
        theta, theta_dot: flexion angle (rad) and velocity (rad/s), ``(n, n_joints)``.
        tau: joint torque about the flexion axis, N m (> 0: flexing), ``(n, n_joints)``.
        time: s, ``(n,)`` (for reports), or None.
    """

    joint_names: tuple
    theta: np.ndarray
    theta_dot: np.ndarray
    tau: np.ndarray
    time: np.ndarray | None = None

    def __post_init__(self):
        shape = (len(self.theta), len(self.joint_names))
        for name in ("theta", "theta_dot", "tau"):
            a = getattr(self, name)
            if a.shape != shape:
                raise ValueError(f"TorqueSamples.{name} has shape {a.shape}, expected {shape}")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"TorqueSamples.{name} holds non-finite values")

    @classmethod
    def from_model_coordinates(cls, mtgs: MTGSet, q, qdot, tau, time=None):
        """Samples from model coordinates (columns in ``mtgs.joint_names`` order)."""
        sign = np.array([j.flexion_sign for j in mtgs.joints], dtype=float)
        q, qdot, tau = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qdot, tau))
        return cls(mtgs.joint_names, q * sign, qdot * sign, tau * sign,
                   None if time is None else np.asarray(time, dtype=float))

    def __len__(self):
        return len(self.theta)

    def select(self, mask) -> "TorqueSamples":
        """The frames where ``mask`` is true (a boolean array or indices)."""
        return TorqueSamples(self.joint_names, self.theta[mask], self.theta_dot[mask],
                             self.tau[mask], None if self.time is None else self.time[mask])

    @staticmethod
    def concat(*parts: "TorqueSamples") -> "TorqueSamples":
        """The frames of several sample sets (same joints), one after the other."""
        names = {p.joint_names for p in parts}
        if len(names) != 1:
            raise ValueError(f"samples of different joints cannot be joined: {names}")
        times = None if any(p.time is None for p in parts) else np.concatenate(
            [p.time for p in parts])
        return TorqueSamples(parts[0].joint_names,
                             *(np.concatenate([getattr(p, n) for p in parts])
                               for n in ("theta", "theta_dot", "tau")), times)

    def only_joints(self, joints) -> "TorqueSamples":
        """The same frames with torques kept only at ``joints`` (others set to 0, so
        they ask nothing of their MTGs): e.g. one leg's joints and the lumbar."""
        keep = np.array([j in set(joints) for j in self.joint_names])
        unknown = set(joints) - set(self.joint_names)
        if unknown:
            raise KeyError(f"unknown joint(s) {sorted(unknown)}; known: {self.joint_names}")
        return dataclasses.replace(self, tau=np.where(keep, self.tau, 0.0))


# ------------------------------------------------------------------------------- ranges
@dataclass(frozen=True)
class Bound:
    low: float
    high: float
    cited: bool
    source: str


@dataclass(frozen=True)
class IdentificationRanges:
    """Bounds and prior spreads of the identified parameters (a ranges file)."""

    name: str
    bounds: dict
    spread: dict
    path: str = ""

    def bound(self, group: str, kind: str, name: str) -> Bound | None:
        """The range of ``name`` for one MTG: the most specific entry of the file."""
        for g, k in ((group, kind), (group, "*"), ("*", kind), ("*", "*")):
            b = self.bounds.get((g, k, name))
            if b is not None:
                return b
        return None

    def sd(self, name: str, prior: float) -> float:
        s = self.spread[name]
        return s["relative"] * abs(prior) if "relative" in s else s["absolute"]


def load_ranges(ranges="hat2d", _seen=()) -> IdentificationRanges:
    """Ranges from an :class:`IdentificationRanges`, a bundled name or a JSON path.

    A file may name a ``"base"`` (a bundled name or a path): it then holds the base's
    ranges and spreads, its own entries added or replacing the base's entry for the same
    (group, kind, parameter), e.g. ``hat2d-fast`` = ``hat2d`` plus velocity ranges.
    """
    if isinstance(ranges, IdentificationRanges):
        return ranges
    path = resolve_json(ranges, RANGE_DIR, "ranges")
    try:
        with open(path) as f:
            doc = json.load(f)
        base = None
        if "base" in doc:
            if os.path.realpath(path) in _seen:
                raise ValueError(f"'base' {doc['base']!r} makes a cycle")
            base = load_ranges(doc["base"], (*_seen, os.path.realpath(path)))
        bounds = dict(base.bounds) if base else {}
        for group, kinds in (doc["ranges"] if base is None else doc.get("ranges", {})).items():
            for kind, fields in kinds.items():
                for name, b in fields.items():
                    if name not in FITTABLE:
                        raise ValueError(f"{group}.{kind}: {name!r} is not one of {FITTABLE}")
                    if not float(b["low"]) < float(b["high"]):
                        raise ValueError(f"{group}.{kind}.{name}: low must be < high")
                    bounds[(group, kind, name)] = Bound(float(b["low"]), float(b["high"]),
                                                        bool(b.get("cited", False)),
                                                        str(b.get("source", "")))
        spread = {**(base.spread if base else {}), **doc.get("spread", {})}
        for name in FITTABLE:
            if name not in spread or not ({"relative", "absolute"} & set(spread[name])):
                raise ValueError(f"spread.{name}: give 'relative' or 'absolute'")
    except (KeyError, TypeError, ValueError, AttributeError, FileNotFoundError,
            json.JSONDecodeError) as e:  # a base's own error names the base's file
        raise ValueError(f"{path}: not a valid ranges file ({type(e).__name__}: {e})") from None
    return IdentificationRanges(doc.get("name", os.path.basename(path)), bounds, spread, path)


# ------------------------------------------------------------------------------ capacity
def capacity(samples: TorqueSamples, mtgs: MTGSet, smooth_fv: bool = True):
    """Torque (N m, >= 0) of each joint's flexor and extensor at full activation on
    every sample (:func:`~mtg_envs.mtg.torque.per_unit_torque`, no passive element): two
    arrays ``(n, n_joints)`` in the samples' joint order."""
    sub = MTGSet(mtgs.name, tuple(mtgs[j] for j in samples.joint_names), mtgs.source)
    P = sub.arrays()  # MTG i belongs to sample column P.joint_of[i]; flexor, extensor
    per = P.tau0 * per_unit_torque(samples.theta[:, P.joint_of],
                                   samples.theta_dot[:, P.joint_of], 1.0, P,
                                   MTGOptions(smooth_fv=smooth_fv))
    return per[:, 0::2], per[:, 1::2]


def shortfall(samples: TorqueSamples, mtgs: MTGSet, a_max: float = 1.0,
              smooth_fv: bool = True) -> dict:
    """Where the MTGs cannot produce the samples' torques on the samples' motion.

    The library's one capacity check (identification, reproduction, tracking reports).
    Per frame and joint, the MTG pulling the way of ``tau`` at activation ``a_max`` gives
    ``a_max * tau0 * fA * fV`` (:func:`capacity`, no passive element); the shortfall is how
    much ``|tau|`` exceeds it. Returns ``{joint: {"frames_short": fraction of frames,
    "rms_shortfall": N m (RMS over all frames), "max_shortfall": N m, "mtg": "flexor" /
    "extensor" (the one most often short, None if none), "fA", "fV": its mean fA and fV
    over its short frames}}``.
    """
    from .curves import active_torque_angle, force_velocity

    flex, ext = capacity(samples, mtgs, smooth_fv)
    flexing = samples.tau > 0
    gap = np.maximum(np.abs(samples.tau) - a_max * np.where(flexing, flex, ext), 0.0)
    sub = MTGSet(mtgs.name, tuple(mtgs[j] for j in samples.joint_names), mtgs.source)
    P = sub.arrays()
    theta, theta_dot = samples.theta[:, P.joint_of], samples.theta_dot[:, P.joint_of]
    fa = active_torque_angle(theta, P.h, P.k, P.p)
    fv = force_velocity(P.lengthening_gain * theta_dot, smooth=smooth_fv)
    out = {}
    for k, j in enumerate(samples.joint_names):
        short = gap[:, k] > 1e-9
        n_flex, n_ext = int(np.sum(short & flexing[:, k])), int(np.sum(short & ~flexing[:, k]))
        main = None if not short.any() else "flexor" if n_flex >= n_ext else "extensor"
        sel = short & (flexing[:, k] if main == "flexor" else ~flexing[:, k])
        m = 2 * k + (main == "extensor")
        out[j] = {"frames_short": float(np.mean(short)) if len(short) else 0.0,
                  "rms_shortfall": float(np.sqrt(np.mean(gap[:, k] ** 2))) if len(gap) else 0.0,
                  "max_shortfall": float(gap[:, k].max()) if len(gap) else 0.0,
                  "mtg": main,
                  "fA": float(np.mean(fa[sel, m])) if main else None,
                  "fV": float(np.mean(fv[sel, m])) if main else None}
    return out


# -------------------------------------------------------------------------- the fit
@dataclass
class IdentificationResult:
    """A fitted table and what was fitted on what.

    ``parameters``: one row per fitted parameter (group, kind, name, prior, fitted,
    low, high, cited, source, at_bound). ``short_prior`` / ``short_fitted``:
    :func:`shortfall` at activation 1 on the identification samples.
    """

    table: MTGSet
    parameters: list
    short_prior: dict
    short_fitted: dict
    mode: str
    a_max: float
    n_samples: int
    share_sides: bool
    success: bool
    status: str
    iterations: int
    solve_s: float
    ranges: str
    notes: list = field(default_factory=list)

    def summary(self) -> dict:
        return {k: v for k, v in dataclasses.asdict(self).items() if k != "table"} | {
            "table": self.table.name}


def identify(samples: TorqueSamples, prior=HAT2D, ranges="hat2d", *, free=FITTABLE,
             share_sides: bool = True, a_max: float = 0.9, mode: str = "envelope",
             slack_weight: float = 1e6, fit_weight: float = 1e6, smooth_fv: bool = True,
             name: str | None = None, verbose: bool = False) -> IdentificationResult:
    """Fit MTG parameters to ``samples`` (see the module docstring).

    Args:
        samples: joint states and torques (:class:`TorqueSamples`).
        prior: the table the fit starts from and is regularised towards.
        ranges: bounds and spreads (a bundled name, a path or IdentificationRanges).
        free: which of :data:`FITTABLE` may be fitted (where a range exists).
        share_sides: one parameter set for a joint's right and left MTGs.
        a_max: activation at which the MTGs must produce the torques (envelope) or
            at which the samples were produced (maximal), in (0, 1].
        mode: ``"envelope"`` (submaximal data such as gait) or ``"maximal"``.
    """
    import casadi as ca

    prior = load_table(prior)
    rg = load_ranges(ranges)
    if mode not in ("envelope", "maximal"):
        raise ValueError(f"mode must be 'envelope' or 'maximal', got {mode!r}")
    if not 0.0 < a_max <= 1.0:
        raise ValueError(f"a_max must be in (0, 1], got {a_max}")
    bad = set(free) - set(FITTABLE)
    if bad:
        raise ValueError(f"free: unknown parameter(s) {sorted(bad)}; fittable: {FITTABLE}")
    missing = set(samples.joint_names) - set(prior.joint_names)
    if missing:
        raise KeyError(f"{prior.name} has no MTGs for {sorted(missing)}")
    if len(samples) == 0:
        raise ValueError("no samples to identify from")

    # one decision variable per (group, kind, parameter) with a range
    variables, values = [], {}
    z = []
    for jn in samples.joint_names:
        grp = joint_group(jn) if share_sides else jn
        for kind in KINDS:
            m = getattr(prior[jn], kind)
            for pname in FITTABLE:
                key = (grp, kind, pname)
                if key in values:
                    continue
                b = rg.bound(joint_group(jn), kind, pname) if pname in free else None
                x0 = float(getattr(m, pname))
                if b is None:
                    values[key] = x0
                    continue
                sd = rg.sd(pname, x0)
                zi = ca.SX.sym(f"{grp}_{kind}_{pname}")
                z.append(zi)
                variables.append(dict(key=key, prior=x0, sd=sd, bound=b))
                values[key] = x0 + sd * zi

    flex_sign = {"flexor": 1.0, "extensor": -1.0}
    residuals = []
    for k, jn in enumerate(samples.joint_names):
        grp = joint_group(jn) if share_sides else jn
        for kind in KINDS:
            tau = samples.tau[:, k] * flex_sign[kind]
            rows = np.nonzero(tau > 1e-6)[0]
            if len(rows) == 0:
                continue
            tau0, h, p, qdm = (values[(grp, kind, n)] for n in ("tau0", "h", "p", "qdot_max"))
            kk = getattr(prior[jn], kind).k
            th = ca.DM(samples.theta[rows, k])
            thd = ca.DM(samples.theta_dot[rows, k])
            cap = tau0 * active_torque_angle(th, h, kk, p) * force_velocity(
                -flex_sign[kind] * thd / qdm, smooth=smooth_fv)
            scale = getattr(prior[jn], kind).tau0
            residuals.append((a_max * cap - ca.DM(tau[rows])) / scale)
    if not z:
        raise ValueError("nothing to fit: no parameter of `free` has a range in "
                         f"{rg.path or rg.name}")
    zv = ca.vertcat(*z)
    r = ca.vertcat(*residuals) if residuals else ca.DM.zeros(0)
    prior_term = ca.sumsqr(zv)
    lbz = [(v["bound"].low - v["prior"]) / v["sd"] for v in variables]
    ubz = [(v["bound"].high - v["prior"]) / v["sd"] for v in variables]
    if mode == "envelope":
        s = ca.SX.sym("slack", r.shape[0])
        xs = ca.vertcat(zv, s)
        f = prior_term + slack_weight * ca.sumsqr(s)
        g = r + s                      # a_max * capacity - demand + slack >= 0
        lbx = lbz + [0.0] * r.shape[0]
        ubx = ubz + [np.inf] * r.shape[0]
        nlp = {"x": xs, "f": f, "g": g}
        lbg, ubg = [0.0] * r.shape[0], [np.inf] * r.shape[0]
    else:
        xs = zv
        f = prior_term + fit_weight * ca.sumsqr(r) / max(r.shape[0], 1)
        nlp = {"x": xs, "f": f}
        lbx, ubx, lbg, ubg = lbz, ubz, [], []
    opts = {"ipopt.print_level": 5 if verbose else 0, "print_time": False,
            "ipopt.tol": 1e-10, "ipopt.max_iter": 1000, "ipopt.sb": "yes"}
    solver = ca.nlpsol("identify", "ipopt", nlp, opts)
    x_init = np.zeros(xs.shape[0])
    t0 = time.perf_counter()
    sol = solver(x0=x_init, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    solve_s = time.perf_counter() - t0
    stats = solver.stats()
    z_opt = np.array(sol["x"]).ravel()[:len(z)]

    fitted = {}
    rows = []
    for v, zi in zip(variables, z_opt):
        x = float(np.clip(v["prior"] + v["sd"] * zi, v["bound"].low, v["bound"].high))
        fitted[v["key"]] = x
        b = v["bound"]
        tol = 1e-6 * max(1.0, abs(b.high - b.low))
        rows.append({"group": v["key"][0], "kind": v["key"][1], "name": v["key"][2],
                     "prior": v["prior"], "fitted": x, "low": b.low, "high": b.high,
                     "cited": b.cited, "source": b.source,
                     "at_bound": bool(x - b.low < tol or b.high - x < tol)})
    table = _replace(prior, fitted, share_sides,
                     name or f"{prior.name}-fitted",
                     f"identified from {len(samples)} frames ({mode}, a_max {a_max}) "
                     f"starting from {prior.name}; ranges {rg.name}")
    notes = [f"{r['group']} {r['kind']} {r['name']}: bound of ours, not cited ({r['source']})"
             for r in rows if not r["cited"]]
    return IdentificationResult(
        table=table, parameters=rows,
        short_prior=shortfall(samples, prior, 1.0, smooth_fv),
        short_fitted=shortfall(samples, table, 1.0, smooth_fv), mode=mode, a_max=a_max,
        n_samples=len(samples), share_sides=share_sides,
        success=bool(stats["success"]), status=str(stats["return_status"]),
        iterations=int(stats["iter_count"]), solve_s=solve_s,
        ranges=rg.path or rg.name, notes=notes)


def _replace(prior: MTGSet, fitted: dict, share_sides: bool, name: str, source: str):
    joints = []
    for j in prior.joints:
        grp = joint_group(j.joint) if share_sides else j.joint
        pair = {kind: dataclasses.replace(
            getattr(j, kind), **{n: fitted[(grp, kind, n)] for n in FITTABLE
                                 if (grp, kind, n) in fitted}) for kind in KINDS}
        joints.append(dataclasses.replace(j, **pair))
    return dataclasses.replace(prior, name=name, joints=tuple(joints), source=source)
