"""ExternalLoads and .trc readers."""

import numpy as np
import pytest

from mtg_envs.data import ExternalLoadsError, TRCFormatError, read_external_loads, read_trc

LOADS = """<?xml version="1.0"?>
<OpenSimDocument Version="30000"><ExternalLoads name="x"><objects>
<ExternalForce name="right"><isDisabled>false</isDisabled><applied_to_body>calcn_r</applied_to_body>
<force_expressed_in_body>ground</force_expressed_in_body><point_expressed_in_body>ground</point_expressed_in_body>
<force_identifier>ground_force_v</force_identifier><point_identifier>ground_force_p</point_identifier>
<torque_identifier>ground_torque_</torque_identifier></ExternalForce>
<ExternalForce name="off"><isDisabled>true</isDisabled><applied_to_body>calcn_l</applied_to_body>
<force_identifier>2_v</force_identifier><point_identifier>2_p</point_identifier></ExternalForce>
</objects><datafile>grf.mot</datafile></ExternalLoads></OpenSimDocument>"""


def test_external_loads(tmp_path):
    p = tmp_path / "loads.xml"
    p.write_text(LOADS)
    loads = read_external_loads(p)
    (f,) = loads.forces  # the disabled one is left out
    assert f.body == "calcn_r"
    assert f.force_columns == ("ground_force_vx", "ground_force_vy", "ground_force_vz")
    assert f.torque_columns == ("ground_torque_x", "ground_torque_y", "ground_torque_z")
    assert loads.datafile == str(tmp_path / "grf.mot")


@pytest.mark.parametrize("text, message", [
    ("<x", "not valid XML"),
    ("<OpenSimDocument/>", "no <ExternalLoads>"),
    (LOADS.replace("<applied_to_body>calcn_r</applied_to_body>", ""), "has no <applied_to_body>"),
])
def test_bad_external_loads(tmp_path, text, message):
    p = tmp_path / "loads.xml"
    p.write_text(text)
    with pytest.raises(ExternalLoadsError, match=message):
        read_external_loads(p)


def test_subject01_loads_and_markers(subject01):
    loads = read_external_loads(subject01["subject01_walk_grf.xml"])
    assert [f.body for f in loads.forces] == ["calcn_r", "calcn_l"]
    assert loads.forces[1].point_columns[0] == "1_ground_force_px"
    trc = read_trc(subject01["subject01_walk.trc"])
    assert len(trc.positions) == 41 and trc.rate == 60.0
    np.testing.assert_allclose(trc.positions["R.ASIS"][0], [0.61724762, 1.05527502, 0.17078198])


TRC = ("PathFileType\t4\t(X/Y/Z)\tx.trc\n"
       "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n60\t60\t2\t1\t{units}\n"
       "Frame#\tTime\tM1\t\t\n\t\tX1\tY1\tZ1\n\n1\t0\t1\t2\t3\n2\t0.0167\t4\t\t6\n")


def test_trc_units_and_gaps(tmp_path):
    p = tmp_path / "m.trc"
    p.write_text(TRC.format(units="mm"))
    trc = read_trc(p)
    np.testing.assert_allclose(trc.positions["M1"][0], [0.001, 0.002, 0.003])
    assert np.isnan(trc.positions["M1"][1, 1])  # a gap stays a gap
    p.write_text(TRC.format(units="furlong"))
    with pytest.raises(TRCFormatError, match="unknown Units 'furlong'"):
        read_trc(p)


def test_trc_metadata_with_empty_cells_is_read_by_position(tmp_path):
    p = tmp_path / "m.trc"
    text = TRC.format(units="mm").replace(
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n60\t60\t2\t1\tmm\n",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n60\t\t2\t1\tmm\n")
    p.write_text(text)
    trc = read_trc(p)
    assert trc.rate == 60.0 and trc.positions["M1"].shape == (2, 3)


@pytest.mark.parametrize("change, message", [
    (("\n2\t0.0167\t4\t\t6\n", "\n2\t0.0167\t4\n"), "line 8: row has 3 cells, expected 5"),
    (("\n2\t0.0167\t4\t\t6\n", "\n2\t0.0167\t4\tinf\t6\n"), "non-finite value 'inf' .marker 'M1' y"),
    (("\n2\t0.0167\t4\t\t6\n", "\n2\t0.0167\t4\t1_0\t6\n"), "non-numeric value '1_0'"),
    (("60\t60\t2\t1", "60\t60\ttwo\t1"), "line 3: NumFrames must be an integer, got 'two'"),
    (("\n2\t0.0167\t4\t\t6\n", "\n2\t0.0167\t4\t1e300\t6\n"),
     "line 8: marker 'M1' y = 1e.300 mm is not a plausible position"),
])
def test_trc_bad_values_name_the_line(tmp_path, change, message):
    p = tmp_path / "m.trc"
    p.write_text(TRC.format(units="mm").replace(*change))
    with pytest.raises(TRCFormatError, match=message) as e:
        read_trc(p)
    assert str(p) in str(e.value)
