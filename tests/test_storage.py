"""OpenSim Storage reader: both header versions, units, labels, and every malformed case."""

import numpy as np
import pytest

from mtg_envs.data import (StorageFormatError, coordinates_in_radians, read_storage,
                           short_label, write_storage)

T = np.linspace(0, 0.1, 6)
X = np.column_stack([np.sin(T), np.cos(T), T**2])


@pytest.mark.parametrize("version", [1, 3])
@pytest.mark.parametrize("in_degrees", [False, True])
def test_round_trip(tmp_path, version, in_degrees):
    p = tmp_path / "x.sto"
    write_storage(p, T, X, ["a", "b", "pelvis_tx"], version=version, in_degrees=in_degrees)
    s = read_storage(p)
    assert s.labels == ("a", "b", "pelvis_tx") and s.in_degrees == in_degrees
    np.testing.assert_array_equal(s.time, T)
    np.testing.assert_array_equal(s.values, X)  # repr() round-trips floats exactly
    coords = coordinates_in_radians(s)
    factor = np.pi / 180 if in_degrees else 1.0
    np.testing.assert_allclose(coords["a"], X[:, 0] * factor)
    np.testing.assert_array_equal(coords["pelvis_tx"], X[:, 2])  # translations stay in m


def test_version3_absolute_labels_and_spaces(tmp_path):
    p = tmp_path / "states.sto"
    p.write_text("DataRate=100\nDataType=double\nversion=3\nOpenSimVersion=4.4\n"
                 "inDegrees=no\nendheader\n"
                 "time /jointset/hip_r/hip_flexion_r/value /jointset/hip_r/hip_flexion_r/speed\n"
                 "0.0 0.1 1.0\n0.01 0.2 2.0\n")
    s = read_storage(p)
    assert s.names == ("hip_flexion_r", "hip_flexion_r_speed")
    np.testing.assert_array_equal(s.column("hip_flexion_r"), [0.1, 0.2])
    np.testing.assert_array_equal(s.column("/jointset/hip_r/hip_flexion_r/speed"), [1, 2])
    assert short_label("ground_force_vx") == "ground_force_vx"
    with pytest.raises(KeyError, match="no column 'knee'"):
        s.column("knee")


def test_version1_title_and_trailing_tabs(tmp_path):
    p = tmp_path / "grf.mot"
    p.write_text("my_grf.mot\t\t\nversion=1\t\t\nnRows=2\t\t\nnColumns=3\t\t\n"
                 "inDegrees=yes\t\t\nendheader\t\t\ntime\tfx\tfy\n0\t1\t2\n0.1\t3\t4\n")
    s = read_storage(p)
    assert s.title == "my_grf.mot" and s.in_degrees and s.values.shape == (2, 2)


HEADER = "x\nversion=1\nnRows=2\nnColumns=3\ninDegrees=no\nendheader\ntime\ta\tb\n"


@pytest.mark.parametrize("text, message", [
    ("x\nversion=1\ntime\ta\n0\t1\n", "no 'endheader'"),
    (HEADER + "0\t1\t2\n0.1\t3\n", "line 9: row has 2 values, expected 3"),
    (HEADER + "0\t1\t2\n0.1\tabc\t4\n", "line 9: non-numeric value 'abc'"),
    (HEADER.replace("time\ta\tb", "time\ta\ta") + "0\t1\t2\n0.1\t3\t4\n", "duplicate column label 'a'"),
    (HEADER + "0\t1\t2\n0.1\tnan\t4\n", "line 9: non-finite value 'nan' in column 'a'"),
    (HEADER + "0\t1\t2\n0.1\t3\tinf\n", "line 9: non-finite value 'inf' in column 'b'"),
    (HEADER + "0\t1\t2\nnan\t3\t4\n", "line 9: non-finite value 'nan' in column 'time'"),
    (HEADER + "0\t1\t2\n0.1\t1_000\t4\n", "line 9: non-numeric value '1_000'"),
    # Arabic-Indic digits: Python's float() reads them as 12.0
    (HEADER + "0\t1\t2\n0.1\t\u0661\u0662\t4\n", "line 9: non-numeric value '\u0661\u0662'"),
    (HEADER + "0\t1\t2\n0.1\t1e999\t4\n", "value '1e999' overflows"),
    (HEADER, "no data rows"),
    (HEADER.replace("inDegrees=no", "inDegrees=maybe") + "0\t1\t2\n0.1\t3\t4\n", "inDegrees must be yes or no"),
    (HEADER.replace("version=1", "version=2") + "0\t1\t2\n0.1\t3\t4\n", "unsupported header version=2"),
    (HEADER.replace("time\ta", "t\ta") + "0\t1\t2\n0.1\t3\t4\n", "first column must be 'time'"),
    (HEADER + "0\t1\t2\n0\t3\t4\n", "time must increase"),
    ("DataType=Vec3\nversion=3\nendheader\ntime\ta\n0\t1\n", "DataType=Vec3 is not supported"),
])
def test_malformed_files_are_explained(tmp_path, text, message):
    p = tmp_path / "bad.sto"
    p.write_text(text)
    with pytest.raises(StorageFormatError, match=message) as e:
        read_storage(p)
    assert str(p) in str(e.value)


def test_reads_subject01_files(subject01):
    ik = read_storage(subject01["subject01_walk_IK.mot"])
    assert ik.in_degrees and ik.values.shape == (151, 10)
    coords = coordinates_in_radians(ik)
    assert abs(coords["pelvis_ty"][0] - 1.0179025) < 1e-7  # metres, not converted
    assert abs(coords["pelvis_tilt"][0] - np.radians(10.32995988)) < 1e-9
    grf = read_storage(subject01["subject01_walk_grf.mot"])
    assert grf.values.shape == (1501, 18) and grf.title == "subject01_walk1_grf.mot"
    idt = read_storage(subject01["subject01_walk_ID.sto"])
    assert not idt.in_degrees and "lumbar_extension_moment" in idt


def test_header_counts_are_advisory_as_in_opensim(tmp_path):
    from mtg_envs.data.storage import StorageWarning

    p = tmp_path / "ik.sto"
    p.write_text(HEADER.replace("nColumns=3", "nColumns=4") + "0\t1\t2\n")
    with pytest.warns(StorageWarning, match="nRows=2 but the file has 1 data rows") as w:
        s = read_storage(p)
    assert any("nColumns=4" in str(x.message) for x in w)
    assert s.values.shape == (1, 2)
    # the old header's "datarows N" (OpenSim's Hamner GRF file: 901 said, 601 held)
    old = tmp_path / "old.mot"
    old.write_text("name old.mot\ndatacolumns 3\ndatarows 5\nrange 0 1\nendheader\n"
                   "time\ta\tb\n0\t1\t2\n0.1\t3\t4\n")
    with pytest.warns(StorageWarning, match="datarows=5 but the file has 2 data rows"):
        s = read_storage(old)
    assert s.values.tolist() == [[1, 2], [3, 4]]


def test_tab_labels_over_space_rows_and_non_utf8(tmp_path):
    p = tmp_path / "mixed.sto"
    p.write_text(HEADER + "0 1 2\n0.1  3  4\n")
    assert read_storage(p).values.tolist() == [[1, 2], [3, 4]]
    bad = tmp_path / "latin1.sto"
    bad.write_bytes((HEADER + "0\t1\t2\n").encode() + b"\xe9\n")
    with pytest.raises(StorageFormatError, match=r"latin1.sto, line 9: not UTF-8"):
        read_storage(bad)
