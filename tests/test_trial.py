"""GaitTrial on subject01: units, smoothing, derivatives, events, windows."""

import numpy as np
import pytest

from mtg_envs.data import GaitTrial, detect_events, lowpass, subject01_trial


@pytest.fixture(scope="module")
def trial(subject01):
    return subject01_trial()


def test_units_and_grid(trial):
    assert trial.coordinate_names[:3] == ("pelvis_tilt", "pelvis_tx", "pelvis_ty")
    ty = trial.q[:, trial.column("pelvis_ty")]
    assert 0.9 < ty.mean() < 1.1  # metres
    knee = trial.q[:, trial.column("knee_angle_r")]
    assert -1.3 < knee.min() < -1.1 and knee.max() < 0.2  # radians, negative in flexion
    assert trial.q.shape == (151, 10) and trial.id_torques.shape == (151, 10)
    assert set(trial.loads) == {"calcn_r", "calcn_l"}
    assert trial.loads["calcn_r"].force.shape == (151, 3)


def test_derivatives_are_consistent(trial):
    t = trial.time
    for x, dx in ((trial.q, trial.qdot), (trial.qdot, trial.qddot)):
        fd = np.gradient(x, t, axis=0)
        inner = slice(3, -3)
        scale = np.abs(dx[inner]).max(axis=0) + 1e-9
        assert np.all(np.abs(fd[inner] - dx[inner]).max(axis=0) / scale < 0.05)


def test_lowpass_is_zero_lag():
    t = np.arange(0, 2, 1 / 60)
    x = np.sin(2 * np.pi * 1.0 * t)[:, None]  # 1 Hz passes a 6 Hz filter unchanged
    y = lowpass(x, t, 6.0)
    assert np.abs(y - x)[20:-20].max() < 0.01
    noisy = x + 0.2 * np.sin(2 * np.pi * 25 * t)[:, None]
    assert np.abs(lowpass(noisy, t, 6.0) - x)[20:-20].max() < 0.02


def test_events_match_source(trial):
    """SOURCE.md: right foot loaded 0.618-1.408 s and from 1.853 s; left 1.247-2.017 s."""
    r, l = trial.events["calcn_r"], trial.events["calcn_l"]
    assert r.heel_strikes[:2] == pytest.approx((0.618, 1.853), abs=2e-3)
    assert 1.408 in [pytest.approx(x, abs=2e-3) for x in r.toe_offs]
    assert l.heel_strikes[0] == pytest.approx(1.247, abs=3e-3)
    assert l.toe_offs == pytest.approx((0.787, 2.017), abs=2e-3)


def test_detect_events_interpolates():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    ev = detect_events(t, np.array([0.0, 40.0, 40.0, 0.0]), threshold=20.0)
    assert ev.heel_strikes == (0.5,) and ev.toe_offs == (2.5,)


def test_gait_cycle_and_fraction(trial):
    cycle = trial.gait_cycle("calcn_r")
    assert cycle.time[0] >= 0.618 and cycle.time[-1] <= 1.853
    assert len(cycle.time) == 74
    short = trial.gait_cycle("calcn_r", fraction=0.8)
    assert short.time[-1] <= 0.618 + 0.8 * (1.853 - 0.618) + 1e-9
    assert np.all(short.loads["calcn_l"].force[:, 1] >= 0)
    with pytest.raises(ValueError, match="no complete cycle"):
        trial.gait_cycle("calcn_r", index=1)
    with pytest.raises(KeyError, match="no GRF on 'calcn'"):
        trial.gait_cycle("calcn")


def test_bad_trial_inputs(subject01, tmp_path):
    short_grf = tmp_path / "grf.mot"
    lines = open(subject01["subject01_walk_grf.mot"]).read().splitlines()
    # keep the header and the first 0.5 s of forces only
    end = next(i for i, line in enumerate(lines) if line.startswith("endheader"))
    kept = lines[:end + 2] + lines[end + 2:end + 2 + 300]
    text = "\n".join(kept).replace("nRows=1501", "nRows=300")
    short_grf.write_text(text + "\n")
    with pytest.raises(ValueError, match="not the coordinates.*would be extrapolated"):
        GaitTrial.from_files(subject01["subject01_walk_IK.mot"], short_grf,
                             subject01["subject01_walk_grf.xml"])


def _copy_trial(subject01, tmp_path, edit_ik=None, edit_grf=None, edit_id=None):
    import shutil

    paths = {}
    for key, name, edit in (("ik", "subject01_walk_IK.mot", edit_ik),
                            ("grf", "subject01_walk_grf.mot", edit_grf),
                            ("id", "subject01_walk_ID.sto", edit_id)):
        dst = tmp_path / name
        if edit is None:
            shutil.copy(subject01[name], dst)
        else:
            lines = open(subject01[name]).read().splitlines()
            dst.write_text("\n".join(edit(lines)) + "\n")
        paths[key] = str(dst)
    shutil.copy(subject01["subject01_walk_grf.xml"], tmp_path / "subject01_walk_grf.xml")
    return GaitTrial.from_files(paths["ik"], paths["grf"], str(tmp_path / "subject01_walk_grf.xml"),
                                paths["id"])


def _set_cell(lines, row_offset, column, value):
    end = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")
    k = end + 2 + row_offset  # labels after endheader, then the rows
    cells = lines[k].split("\t")
    cells[column] = value
    lines[k] = "\t".join(cells)
    return lines


def test_an_implausible_coordinate_refuses_the_trial_only_where_a_model_maps_it(
        subject01, tmp_path):
    """An implausible value in a coordinate column is a warning when the trial is read
    and an error when a model maps that coordinate; a column no model maps (coupled or
    auxiliary coordinates of real files, some in other units) never refuses the trial."""
    import mujoco

    from mtg_envs.assets_path import asset_path
    from mtg_envs.data.storage import StorageWarning
    from mtg_envs.dynamics.trial_id import in_model_coordinates

    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    mapped = lambda lines: _set_cell(lines, 10, 3, "1e300")  # noqa: E731  (a model column)

    def extra(lines):  # an auxiliary column in degrees*1000 beside the real ones
        end = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")
        out = lines[:end + 1] + [lines[end + 1] + "\tknee_angle_r_beta"]
        return out + [row + "\t5e6" for row in lines[end + 2:] if row.strip()]

    for sub in ("a", "b"):
        (tmp_path / sub).mkdir()
    with pytest.warns(StorageWarning, match="is not a plausible value"):
        bad = _copy_trial(subject01, tmp_path / "a", edit_ik=mapped)
    with pytest.raises(ValueError, match="pelvis_ty.*data row 11.*is not a plausible value"):
        in_model_coordinates(bad, model)
    with pytest.warns(StorageWarning, match="knee_angle_r_beta"):  # implausible, no ID column
        aux = _copy_trial(subject01, tmp_path / "b", edit_ik=extra)
    mapped_aux = in_model_coordinates(aux, model)
    assert mapped_aux.q.shape[1] == model.njnt and np.isfinite(mapped_aux.id_torques).all()


@pytest.mark.parametrize("which, value, message", [
    ("grf", "nan", "non-finite value 'nan'"),
    ("id", "nan", "non-finite value 'nan'"),
])
def test_bad_values_in_any_trial_file_are_refused(subject01, tmp_path, which, value, message):
    edit = lambda lines: _set_cell(lines, 10, 3, value)  # noqa: E731
    with pytest.raises(ValueError, match=message) as e:
        _copy_trial(subject01, tmp_path, **{f"edit_{which}": edit})
    assert "row" in str(e.value) or "line" in str(e.value)


def test_gait_cycles_come_only_from_heel_strikes_inside_the_data(trial):
    late = trial.window(0.7, trial.time[-1])  # the first right heel strike (0.618 s) cut off
    cycle = late.gait_cycle("calcn_r") if len([
        h for h in late.events["calcn_r"].heel_strikes if h >= 0.7]) >= 2 else None
    if cycle is None:
        with pytest.raises(ValueError, match="within the coordinates"):
            late.gait_cycle("calcn_r")
    else:
        assert cycle.time[0] >= 0.7 - 1e-9


def test_half_a_cycle_mirrored_is_a_full_symmetric_cycle(trial):
    full = trial.mirrored_cycle("calcn_r")
    hs_l = trial.events["calcn_l"].heel_strikes[0]  # 1.245 s, half way through
    half = trial.window(trial.events["calcn_r"].heel_strikes[0], hs_l)
    n = len(half.time)
    assert len(full.time) == 2 * n - 1 and np.all(np.diff(full.time) > 0)
    r, left = full.column("knee_angle_r"), full.column("knee_angle_l")
    np.testing.assert_array_equal(full.q[n:, r], half.q[1:, left])  # sides exchanged
    np.testing.assert_array_equal(full.loads["calcn_l"].force[n:],
                                  half.loads["calcn_r"].force[1:])
    tx = full.column("pelvis_tx")
    advance = half.q[-1, tx] - half.q[0, tx]
    np.testing.assert_allclose(full.q[n:, tx], half.q[1:, tx] + advance)
    # close to the measured second half (subject01 walks nearly symmetrically)
    real = trial.window(hs_l, trial.events["calcn_r"].heel_strikes[1])
    m = min(len(real.time), n) - 1
    err = np.degrees(np.abs(full.q[n:n + m - 1, r] - real.q[1:m, real.column("knee_angle_r")]))
    assert err.mean() < 3.0  # measured 1.9 deg (hips 1.9, ankles 2.2)
    cycle = full.gait_cycle("calcn_r")  # usable as a gait cycle
    assert cycle.time[0] == full.time[0] and cycle.time[-1] == full.time[-1]


def test_mirroring_refuses_3d_data(gait2354):
    t = GaitTrial.from_files(gait2354["subject01_walk1_ik.mot"], gait2354["subject01_walk1_grf.mot"],
                             gait2354["subject01_walk1_grf.xml"])
    with pytest.raises(ValueError, match="mirroring is for planar data"):
        t.mirrored_cycle("calcn_r")


def test_half_cycle_runs_from_one_heel_strike_to_the_other_foots(trial):
    half = trial.half_cycle("calcn_r")
    right = [h for h in trial.events["calcn_r"].heel_strikes if h >= trial.time[0]]
    left = [h for h in trial.events["calcn_l"].heel_strikes if h > right[0]]
    assert half.time[0] == pytest.approx(right[0], abs=1 / 60)
    assert half.time[-1] == pytest.approx(left[0], abs=1 / 60)
    assert 0.5 < half.time[-1] - half.time[0] < 0.7  # subject01: 0.61 s
    with pytest.raises(KeyError, match="no GRF on 'pelvis'"):
        trial.half_cycle("pelvis")
    with pytest.raises(ValueError, match="none number 9"):
        trial.half_cycle("calcn_r", index=9)


def test_a_trial_without_an_id_file_gets_our_inverse_dynamics_everywhere(subject01):
    """Without an ID file the library's own ID (RNEA with the trial's GRF) becomes the
    trial's torques, in tracking and in the env's torque reference, and says so; on
    subject01 it is within about 1 N m of OpenSim's ID (the joints)."""
    import mujoco

    from mtg_envs.assets_path import asset_path
    from mtg_envs.data import GaitTrial, subject01_trial
    from mtg_envs.dynamics.trial_id import (OWN_ID_SOURCE, in_model_coordinates,
                                            with_inverse_dynamics)
    from mtg_envs.envs.reference import CyclicReference
    from mtg_envs.ocp import track

    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    with_file = subject01_trial()
    assert with_file.torque_source == "OpenSim ID file (subject01_walk_ID.sto)"
    assert with_inverse_dynamics(with_file, model) is with_file
    bare = GaitTrial.from_files(subject01["subject01_walk_IK.mot"],
                                subject01["subject01_walk_grf.mot"],
                                subject01["subject01_walk_grf.xml"])
    assert bare.id_torques is None and bare.torque_source is None
    ours = with_inverse_dynamics(bare, model)
    assert ours.torque_source == OWN_ID_SOURCE and ours.in_model_coordinates
    theirs = in_model_coordinates(with_file, model)
    joints = [ours.coordinate_names.index(j) for j in ("hip_flexion_r", "knee_angle_r",
                                                        "ankle_angle_r", "lumbar_extension")]
    err = np.sqrt(np.mean((ours.id_torques[:, joints] - theirs.id_torques[:, joints]) ** 2, 0))
    assert err.max() < 2.0, err
    window = bare.gait_cycle("calcn_r", fraction=0.25)
    res = track(window, model, "TD")
    assert res.success and res.torque_source == OWN_ID_SOURCE
    assert res.summary()["torque_source"] == OWN_ID_SOURCE
    ref = CyclicReference(bare.gait_cycle("calcn_r"), model, 0.008)
    assert ref.tau is not None and ref.torque_source == OWN_ID_SOURCE


def _endheader(lines):
    return next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")


def _first_rows(n):
    return lambda lines: lines[:_endheader(lines) + 2 + n]


def _shift_time(dt):
    def edit(lines):
        k = _endheader(lines) + 2
        rows = [line.split("\t") for line in lines[k:] if line.strip()]
        return lines[:k] + ["\t".join([f"{float(r[0]) + dt:.8f}"] + r[1:]) for r in rows]
    return edit


@pytest.mark.parametrize("edit, message", [
    (_first_rows(60), r"covers .* not the coordinates'.*extrapolated"),  # 1 s of 2.5 s
    (_shift_time(100.0), r"covers 100.* not the coordinates'"),
])
def test_an_id_file_that_does_not_span_the_trial_is_refused(subject01, tmp_path, edit, message):
    """np.interp would hold the ID's last torque as a constant (up to 172 N m off)."""
    with pytest.raises(ValueError, match=message):
        _copy_trial(subject01, tmp_path, edit_id=edit)


def test_a_centre_of_pressure_kilometres_away_is_refused(subject01, tmp_path):
    edit = lambda lines: _set_cell(lines, 10, 4, "5000")  # noqa: E731  (ground_force_px)
    with pytest.raises(ValueError, match="ground_force_px.*5000 m.*centre of pressure"):
        _copy_trial(subject01, tmp_path, edit_grf=edit)


def test_two_forces_on_one_foot_are_refused(subject01, tmp_path):
    """The second ExternalForce on calcn_r used to replace the first without a word."""
    xml = open(subject01["subject01_walk_grf.xml"]).read().replace("calcn_l", "calcn_r")
    path = tmp_path / "loads.xml"
    path.write_text(xml)
    with pytest.raises(ValueError, match="two forces are applied to 'calcn_r'"):
        GaitTrial.from_files(subject01["subject01_walk_IK.mot"],
                             subject01["subject01_walk_grf.mot"], str(path))
