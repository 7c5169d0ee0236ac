"""A gait trial: coordinates, their derivatives, ground reaction forces, ID torques.

Built from OpenSim files: a coordinates ``.mot``/``.sto`` (IK output), a GRF ``.mot``
with its ExternalLoads ``.xml``, and optionally an inverse-dynamics ``.sto``.

Processing, following OpenSim's Inverse Dynamics tool:

* coordinates are converted to SI (rad, m) and low-pass filtered at ``cutoff`` Hz
  (default 6) with a zero-lag 3rd-order Butterworth filter run forwards and backwards,
  the ends padded by odd reflection of half the samples; ``cutoff=None`` skips it;
* velocities and accelerations are the derivatives of a quintic interpolating spline
  through the filtered samples, evaluated on the coordinates' time grid;
* the GRF are *not* filtered (filtering them at 6 Hz raised the ID torque error
  against OpenSim's to up to 3.6 N m); they are linearly resampled onto the same grid.

All vectors are in OpenSim's ground frame (x forward, y up, z right).
"""

from __future__ import annotations

import os

import warnings
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.interpolate import make_interp_spline
from scipy.signal import butter, filtfilt

from .external_loads import read_external_loads
from .storage import TRANSLATION_SUFFIXES, StorageWarning, coordinates_in_radians, read_storage


@dataclass(frozen=True)
class FootLoad:
    """Ground reaction on one body: force (N), centre of pressure (m), free moment (N m).

    Each is ``(n, 3)`` in the ground frame.
    """

    body: str
    force: np.ndarray
    point: np.ndarray
    torque: np.ndarray

    def _take(self, idx):
        return FootLoad(self.body, self.force[idx], self.point[idx], self.torque[idx])


@dataclass(frozen=True)
class GaitEvents:
    """Heel strikes and toe offs (s) of one foot, from the vertical GRF."""

    heel_strikes: tuple
    toe_offs: tuple


@dataclass(frozen=True)
class GaitTrial:
    """Coordinates and loads of a trial on one time grid.

    Attributes:
        name: label of the trial.
        time: s, ``(n,)``.
        coordinate_names: OpenSim coordinate names, the column order of q.
        q, qdot, qddot: coordinates (rad or m), their velocities and accelerations.
        loads: ``{body: FootLoad}`` (e.g. ``calcn_r``, ``calcn_l``).
        id_torques: ``(n, ncoord)`` generalized forces (N m / N) of an OpenSim ID file,
            or of the library's own inverse dynamics where the trial has none
            (:func:`mtg_envs.dynamics.trial_id.with_inverse_dynamics`), or None.
        torque_source: where ``id_torques`` came from (None without them).
        events: ``{body: GaitEvents}`` found on the raw GRF.
        threshold: vertical force threshold of the events, N.
        in_model_coordinates: the coordinates were mapped onto a model's joints.
    """

    name: str
    time: np.ndarray
    coordinate_names: tuple
    q: np.ndarray
    qdot: np.ndarray
    qddot: np.ndarray
    loads: dict
    id_torques: np.ndarray | None
    events: dict
    threshold: float
    #: set by :func:`mtg_envs.dynamics.trial_id.in_model_coordinates`: the coordinates are
    #: those of a model (its joints' names, order and signs), not the files'
    in_model_coordinates: bool = False
    torque_source: str | None = None
    #: coordinates whose values are not plausible (name -> what is wrong): a warning when
    #: read, an error when a model maps them (:func:`~mtg_envs.dynamics.trial_id.
    #: in_model_coordinates`); a coupled or auxiliary column no model uses never refuses
    #: the trial
    implausible: dict = field(default_factory=dict)

    @classmethod
    def from_files(cls, coordinates, grf, external_loads, inverse_dynamics=None, *,
                   cutoff: float | None = 6.0, threshold: float = 20.0, name=None):
        """Load a trial. ``grf`` may be None to use the ExternalLoads' ``datafile``."""
        table = read_storage(coordinates)
        coords = coordinates_in_radians(table)
        names = tuple(coords)
        t = table.time
        q = np.column_stack([coords[n] for n in names])
        implausible = {}
        for k, n in enumerate(names):
            limit = MAX_TRANSLATION if n.endswith(TRANSLATION_SUFFIXES) else MAX_ANGLE
            problem = _implausible(coordinates, table, k, q[:, k], limit,
                                   "m" if limit == MAX_TRANSLATION else "rad")
            if problem:  # an error only where a model uses the coordinate
                implausible[n] = problem
                warnings.warn(f"{problem} (a model that maps {n!r} refuses the trial; "
                              "one that does not, ignores the column)", StorageWarning,
                              stacklevel=2)
        if len(t) < 8:
            raise ValueError(f"{coordinates}: {len(t)} frames are too few for a trial")
        dt = np.diff(t)
        step = float(np.median(dt))
        uneven = np.flatnonzero(np.abs(dt - step) > 1e-3 * step)
        if uneven.size:
            i = int(uneven[0])
            raise ValueError(f"{coordinates}: frames are not evenly spaced: {dt[i]:g} s from "
                             f"t = {t[i]:g} s (data row {i + 1}) to the next, against "
                             f"{step:g} s elsewhere (a dropped or repeated frame?)")
        if cutoff is not None:
            q = lowpass(q, t, cutoff)
        spline = make_interp_spline(t, q, k=5)
        qdot, qddot = spline.derivative(1)(t), spline.derivative(2)(t)

        spec = read_external_loads(external_loads)
        grf_path = grf if grf is not None else spec.datafile
        if grf_path is None:
            raise ValueError(f"{external_loads} names no datafile: pass the GRF file")
        grf_table = read_storage(grf_path)
        used = {c for f in spec.forces for c in (*f.force_columns, *f.point_columns,
                                                  *f.torque_columns)}
        for k, label in enumerate(grf_table.labels):
            _check_used(grf_path, grf_table, k, grf_table.values[:, k], MAX_LOAD,
                        "N, m or N m", label in used)
        _check_covers(grf_path, grf_table.time, t, "ground reaction forces")
        loads, events = {}, {}
        for f in spec.forces:
            if f.force_expressed_in != "ground" or f.point_expressed_in != "ground":
                raise ValueError(f"{external_loads}: force {f.name!r} is not expressed in "
                                 "ground; only ground-expressed forces and points are read")
            if f.body in loads:
                raise ValueError(f"{external_loads}: two forces are applied to {f.body!r}; "
                                 "one per foot is read (each foot's force, point and torque "
                                 "columns under its own ExternalForce)")
            for c in f.point_columns:
                k = grf_table.labels.index(c)
                problem = _implausible(grf_path, grf_table, k, grf_table.values[:, k],
                                       MAX_POINT, "m")
                if problem:
                    raise ValueError(problem.replace("check the file's units",
                                                     "a centre of pressure; check the units"))

            def cols(names_):
                return np.column_stack([grf_table.column(c) for c in names_])

            raw_force = cols(f.force_columns)
            loads[f.body] = FootLoad(
                f.body, _resample(grf_table.time, raw_force, t),
                _resample(grf_table.time, cols(f.point_columns), t),
                _resample(grf_table.time, cols(f.torque_columns), t) if f.torque_columns
                else np.zeros((len(t), 3)))
            events[f.body] = detect_events(grf_table.time, raw_force[:, 1], threshold)

        id_torques = None
        if inverse_dynamics is not None:
            idt = read_storage(inverse_dynamics)
            _check_covers(inverse_dynamics, idt.time, t, "joint torques")
            wanted = {n + suffix for n in names for suffix in ("_moment", "_force", "")}
            for k, label in enumerate(idt.labels):
                _check_used(inverse_dynamics, idt, k, idt.values[:, k], MAX_LOAD, "N m or N",
                            label in wanted)
            cols_ = []
            for n in names:
                for suffix in ("_moment", "_force", ""):
                    if n + suffix in idt:
                        cols_.append(np.interp(t, idt.time, idt.column(n + suffix)))
                        break
                else:  # NaN: an error only where a model maps the coordinate
                    warnings.warn(f"{inverse_dynamics}: no column for coordinate {n!r} "
                                  f"({n}_moment or {n}_force); a model that maps it "
                                  "refuses the trial's torques", StorageWarning, stacklevel=2)
                    cols_.append(np.full(len(t), np.nan))
            id_torques = np.column_stack(cols_)
        return cls(name=name or str(coordinates), time=t, coordinate_names=names, q=q,
                   qdot=qdot, qddot=qddot, loads=loads, id_torques=id_torques, events=events,
                   threshold=threshold, implausible=implausible,
                   torque_source=None if id_torques is None else
                   f"OpenSim ID file ({os.path.basename(str(inverse_dynamics))})")

    def in_belt_frame(self, speed: float) -> "GaitTrial":
        """The trial seen from a treadmill's belt running backwards at ``speed`` m/s:
        ``pelvis_tx`` and the loads' points move on by ``speed (t - t0)`` (their x, the
        ground frame's forward axis) and ``pelvis_tx``'s velocity by ``speed``. A Galilean
        change of frame: angles, forces, ID torques unchanged. The belt's speed of a trial:
        :func:`mtg_envs.dynamics.belt.belt_speed`."""
        if "pelvis_tx" not in self.coordinate_names:
            raise ValueError("the belt frame moves pelvis_tx; the trial has no such coordinate")
        if speed == 0.0:
            return self
        k = self.coordinate_names.index("pelvis_tx")
        shift = float(speed) * (self.time - self.time[0])
        q, qdot = self.q.copy(), self.qdot.copy()
        q[:, k] += shift
        qdot[:, k] += float(speed)
        loads = {}
        for b, ld in self.loads.items():
            point = ld.point.copy()
            point[:, 0] += shift
            loads[b] = FootLoad(b, ld.force, point, ld.torque)
        return replace(self, name=f"{self.name} (belt frame, {speed:.3f} m/s)", q=q,
                       qdot=qdot, loads=loads)

    # --- selection -----------------------------------------------------------------
    def window(self, start: float, end: float) -> "GaitTrial":
        """The frames with ``start <= t <= end`` (derivatives from the whole trial)."""
        idx = np.flatnonzero((self.time >= start - 1e-9) & (self.time <= end + 1e-9))
        if len(idx) < 2:
            raise ValueError(f"window {start}-{end} s holds fewer than two frames of "
                             f"{self.time[0]}-{self.time[-1]} s")
        return replace(self, time=self.time[idx], q=self.q[idx], qdot=self.qdot[idx],
                       qddot=self.qddot[idx],
                       loads={k: v._take(idx) for k, v in self.loads.items()},
                       id_torques=None if self.id_torques is None else self.id_torques[idx])

    def gait_cycle(self, body="calcn_r", index=0, fraction=1.0) -> "GaitTrial":
        """Heel strike ``index`` of ``body`` to the next one, or its first ``fraction``."""
        if body not in self.events:
            raise KeyError(f"no GRF on {body!r}; loaded bodies are {sorted(self.events)}")
        hs = self._heel_strikes(body)
        if index + 1 >= len(hs):
            raise ValueError(f"{body} has {len(hs)} heel strikes within the coordinates' "
                             f"{self.time[0]:g}-{self.time[-1]:g} s ({hs}): no complete cycle "
                             f"number {index}; use window(t0, t1) for another stretch")
        if not 0 < fraction <= 1:
            raise ValueError(f"fraction must be in (0, 1], got {fraction}")
        start, end = hs[index], hs[index + 1]
        return self.window(start, start + fraction * (end - start))

    def _heel_strikes(self, body) -> list:
        """``body``'s heel strikes inside the coordinates' time (the GRF may cover more)."""
        return [h for h in self.events[body].heel_strikes
                if self.time[0] - 1e-9 <= h <= self.time[-1] + 1e-9]

    def half_cycle(self, body="calcn_r", index=0) -> "GaitTrial":
        """Heel strike ``index`` of ``body`` to the next heel strike of the other foot."""
        if body not in self.events:
            raise KeyError(f"no GRF on {body!r}; loaded bodies are {sorted(self.events)}")
        other = _other_side(body)
        hs = self._heel_strikes(body)
        if index >= len(hs):
            raise ValueError(f"{body} has {len(hs)} heel strikes within the coordinates: "
                             f"none number {index}")
        start = hs[index]
        later = [h for h in self._heel_strikes(other) if h > start] \
            if other in self.events else []
        if not later:
            raise ValueError(f"no {other} heel strike after {body}'s at {start:.3f} s within "
                             "the coordinates: no half cycle")
        return self.window(start, later[0])

    def mirrored_cycle(self, body="calcn_r", index=0) -> "GaitTrial":
        """A full gait cycle of planar, symmetric walking made from half of one.

        The half cycle runs from heel strike ``index`` of ``body`` to the next heel strike
        of the other foot; the second half is that half with left and right exchanged
        (coordinates, their derivatives and ID torques ``*_r`` <-> ``*_l``, the loads on
        ``calcn_r`` <-> ``calcn_l``), ``pelvis_tx`` and the loads' points moved on by the
        half cycle's forward displacement. For planar data only: a coordinate out of the
        sagittal plane would need its sign flipped, and is refused.
        """
        other = _other_side(body)
        if body not in self.events or other not in self.events:
            raise KeyError(f"mirroring needs the GRF of {body!r} and {other!r}; loaded: "
                           f"{sorted(self.events)}")
        out_of_plane = [n for n in self.coordinate_names if n.endswith(OUT_OF_PLANE)]
        if out_of_plane:
            raise ValueError(f"mirroring is for planar data; {out_of_plane} are out of the "
                             "sagittal plane (reduce the model to the planar HAT first)")
        half = self.half_cycle(body, index)
        n = len(half.time)
        swap = [half.coordinate_names.index(_other_side(c)) if _other_side(c) in
                half.coordinate_names else k for k, c in enumerate(half.coordinate_names)]
        shift = np.zeros(len(half.coordinate_names))
        advance = 0.0
        if "pelvis_tx" in half.coordinate_names:
            k = half.coordinate_names.index("pelvis_tx")
            advance = float(half.q[-1, k] - half.q[0, k])
            shift[k] = advance
        dt = float(half.time[-1] - half.time[0])

        def joined(a, offset=0.0):
            return np.vstack([a, a[1:, swap] + offset])

        loads = {}
        for b, ld in half.loads.items():
            src = half.loads.get(_other_side(b), ld)
            point = src.point[1:] + np.array([advance, 0.0, 0.0])
            loads[b] = FootLoad(b, np.vstack([ld.force, src.force[1:]]),
                                np.vstack([ld.point, point]), np.vstack([ld.torque, src.torque[1:]]))
        time = np.r_[half.time, half.time[1:] + dt]
        events = {body: GaitEvents((float(time[0]), float(time[-1])), ()),
                  other: GaitEvents((float(time[n - 1]),), ())}
        return replace(half, name=f"{half.name} (half cycle mirrored)", time=time,
                       q=joined(half.q, shift), qdot=joined(half.qdot),
                       qddot=joined(half.qddot), loads=loads, events=events,
                       id_torques=None if half.id_torques is None else joined(half.id_torques))

    def column(self, name):
        """Index of a coordinate in q's columns."""
        try:
            return self.coordinate_names.index(name)
        except ValueError:
            raise KeyError(f"no coordinate {name!r}; the trial has {self.coordinate_names}") \
                from None


#: Magnitudes beyond which a value is taken for a unit or file error, not data: two
#: turns for a joint angle, 1 km for a position, 1e5 N / N m for a load.
MAX_ANGLE = 4 * np.pi
MAX_TRANSLATION = 1e3
MAX_LOAD = 1e5
#: A force's point of application (the centre of pressure) beyond 20 m of the lab's origin
#: is a unit or file error (a force plate is a metre or two wide).
MAX_POINT = 20.0


def _check_covers(path, time, t, what):
    """``time`` (a file's) spans the coordinates' ``t`` to within half a frame of them:
    interpolation does not extrapolate (it would hold the last value as a constant)."""
    slack = 0.5 * float(np.min(np.diff(t))) if len(t) > 1 else 0.0
    if time[0] > t[0] + slack or time[-1] < t[-1] - slack:
        raise ValueError(f"{path} covers {time[0]:g}-{time[-1]:g} s, not the coordinates' "
                         f"{t[0]:g}-{t[-1]:g} s: its {what} would be extrapolated; give the "
                         "file of the same trial (same time column)")


#: Name endings of coordinates out of the sagittal plane (OpenSim's gait models).
OUT_OF_PLANE = ("_tz", "_list", "_rotation", "_adduction", "_bending", "subtalar_angle_r",
                "subtalar_angle_l")


def _other_side(name: str) -> str:
    """``x_r`` <-> ``x_l``; any other name unchanged."""
    if name.endswith("_r"):
        return name[:-2] + "_l"
    if name.endswith("_l"):
        return name[:-2] + "_r"
    return name


def _implausible(path, table, k, values, limit, unit):
    """What is wrong with a column whose values exceed ``limit`` (None if nothing)."""
    bad = np.flatnonzero(np.abs(values) > limit)
    if not bad.size:
        return None
    i = int(bad[0])
    return (f"{path}: column {table.labels[k]!r}, data row {i + 1} (t = {table.time[i]:g} "
            f"s): {values[i]:g} {unit} is not a plausible value (beyond {limit:g}); check "
            "the file's units and contents")


def _check_used(path, table, k, values, limit, unit, used):
    """An implausible column is an error if the trial uses it, else a warning."""
    problem = _implausible(path, table, k, values, limit, unit)
    if problem and used:
        raise ValueError(problem)
    if problem:
        warnings.warn(f"{problem} (not used: ignored)", StorageWarning, stacklevel=3)


def lowpass(x, t, cutoff, order=3):
    """Zero-lag Butterworth low-pass of the columns of x sampled at times t (uniform)."""
    dt = np.diff(t)
    if np.max(np.abs(dt - dt.mean())) > 1e-3 * dt.mean():
        raise ValueError("low-pass filtering needs uniformly sampled data")
    fs = 1.0 / dt.mean()
    if not 0 < cutoff < fs / 2:
        raise ValueError(f"cutoff {cutoff} Hz must lie below the Nyquist frequency {fs / 2} Hz")
    b, a = butter(order, cutoff / (fs / 2))
    return filtfilt(b, a, x, axis=0, padtype="odd", padlen=min(len(t) // 2, len(t) - 1))


def _resample(t_src, x, t):
    return np.column_stack([np.interp(t, t_src, x[:, i]) for i in range(x.shape[1])])


def detect_events(t, fy, threshold=20.0) -> GaitEvents:
    """Heel strikes (rising) and toe offs (falling) where the vertical force crosses threshold.

    The crossing times are interpolated linearly between samples; a contact already
    present at the first sample is not a heel strike.
    """
    on = fy > threshold
    hs, to = [], []
    for i in np.flatnonzero(on[1:] != on[:-1]):
        # linear interpolation of the crossing between samples i and i + 1
        frac = (threshold - fy[i]) / (fy[i + 1] - fy[i])
        tc = float(t[i] + frac * (t[i + 1] - t[i]))
        (hs if on[i + 1] else to).append(tc)
    return GaitEvents(tuple(hs), tuple(to))
