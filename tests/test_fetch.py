"""Download-with-checksum, tested offline against a local HTTP server."""

import functools
import http.server
import os
import shutil
import threading

import pytest

from mtg_envs.cli import main
from mtg_envs.data import SUBJECT01, ChecksumError, DataNotFoundError, data_path, fetch


def _serve(root, files, paths):
    """A local HTTP server laid out like the upstream folder, serving the shared copies."""
    for name, rel in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(paths[name], root / rel)
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(root))

    class Quiet(handler.func):
        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0),
                                             functools.partial(Quiet, directory=str(root)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    return server


@pytest.fixture
def mirror(tmp_path, subject01):
    root = tmp_path / "mirror"
    server = _serve(root, {n: rel for n, (rel, _) in SUBJECT01.items()}, subject01)
    yield root, f"http://127.0.0.1:{server.server_address[1]}/"
    server.shutdown()
    server.server_close()


def test_the_running_dataset_downloads_under_its_upstream_names(hamner, tmp_path,
                                                               monkeypatch):
    """subject02's files come from Pipelines/Hamner (External_Loads.xml saved under the
    trial's name), checked against their pinned sha256 and sizes; read beside
    MTG_ENVS_DATA's folder afterwards."""
    from mtg_envs.data import DATASETS, data_dir

    files = {n: rel for n, (rel, _, _) in DATASETS["subject02-running"][2].items()}
    server = _serve(tmp_path / "mirror", files, hamner)
    try:
        url = f"http://127.0.0.1:{server.server_address[1]}/"
        dest = tmp_path / "data" / "opensim-hamner2010-running"
        paths = fetch(str(dest), base_url=url, progress=False, dataset="subject02-running")
    finally:
        server.shutdown()
        server.server_close()
    assert sorted(os.path.basename(p) for p in paths.values()) == sorted(files)
    (tmp_path / "data" / "opensim-gait10dof18musc").mkdir()
    monkeypatch.setenv("MTG_ENVS_DATA", str(tmp_path / "data" / "opensim-gait10dof18musc"))
    assert data_dir("subject02-running") == str(dest)
    assert data_path("subject02_running_grf.xml") == str(dest / "subject02_running_grf.xml")
    with pytest.raises(KeyError, match="not files of the dataset"):
        fetch(str(dest), names=["subject01.osim"], dataset="subject02-running")


def test_fetch_downloads_and_verifies(mirror, tmp_path):
    root, url = mirror
    dest = tmp_path / "cache"
    paths = fetch(str(dest), base_url=url, progress=False)
    assert set(paths) == set(SUBJECT01)
    for name, path in paths.items():
        assert open(path, "rb").read() == (root / SUBJECT01[name][0]).read_bytes()
    # a second fetch keeps the verified files
    mtimes = {n: os.path.getmtime(p) for n, p in paths.items()}
    fetch(str(dest), base_url=url, progress=False)
    assert mtimes == {n: os.path.getmtime(p) for n, p in paths.items()}


def test_corrupted_download_leaves_nothing(mirror, tmp_path):
    root, url = mirror
    target = root / SUBJECT01["subject01_walk_ID.sto"][0]
    target.write_bytes(target.read_bytes().replace(b"0.0", b"0.1", 1))
    dest = tmp_path / "cache"
    with pytest.raises(ChecksumError, match="subject01_walk_ID.sto: sha256"):
        fetch(str(dest), base_url=url, names=["subject01_walk_ID.sto"], progress=False)
    assert os.listdir(dest) == []  # no partial or temporary file


def test_cli_fetch_into_cache_then_read(mirror, tmp_path, monkeypatch, capsys):
    _, url = mirror
    monkeypatch.delenv("MTG_ENVS_DATA", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    with pytest.raises(DataNotFoundError, match="mtg-envs data fetch"):
        data_path("subject01.osim")
    assert main(["data", "fetch", "--base-url", url]) == 0
    assert data_path("subject01.osim").startswith(str(tmp_path / "xdg"))
    main(["data", "path"])
    assert str(tmp_path / "xdg") in capsys.readouterr().out


def test_data_setting_errors(tmp_path, monkeypatch):
    monkeypatch.setenv("MTG_ENVS_DATA", str(tmp_path / "nowhere"))
    with pytest.raises(DataNotFoundError, match="is not a folder"):
        data_path("subject01.osim")
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "subject01.osim").write_text("not the model")
    monkeypatch.setenv("MTG_ENVS_DATA", str(tmp_path / "d"))
    with pytest.raises(ChecksumError, match="not the published one"):
        data_path("subject01.osim")
    with pytest.raises(KeyError, match="unknown data file"):
        data_path("subject02.osim")


def test_an_oversized_download_is_cut_at_the_expected_size(mirror, tmp_path):
    root, url = mirror
    target = root / SUBJECT01["subject01_walk_grf.xml"][0]
    target.write_bytes(target.read_bytes() * 100)  # 276 kB for a 2.8 kB file
    dest = tmp_path / "cache"
    with pytest.raises(ChecksumError, match="more than the 2764 bytes"):
        fetch(str(dest), base_url=url, names=["subject01_walk_grf.xml"], progress=False)
    assert os.listdir(dest) == []


def test_a_killed_download_leaves_no_temporary_file_behind(mirror, tmp_path):
    root, url = mirror
    dest = tmp_path / "cache"
    dest.mkdir()
    stale = dest / ".subject01_walk_ID.sto.abc123.part"  # what a killed fetch leaves
    stale.write_bytes(b"half a file")
    fetch(str(dest), base_url=url, names=["subject01_walk_ID.sto"], progress=False)
    assert sorted(os.listdir(dest)) == ["subject01_walk_ID.sto"]


def test_an_offline_fetch_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("MTG_ENVS_DATA", raising=False)
    assert main(["data", "fetch", "--dest", str(tmp_path / "x"), "--base-url",
                 "http://127.0.0.1:9/"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("mtg-envs: downloading subject01.osim from http://127.0.0.1:9/")
    assert not any(line.startswith("Traceback") for line in err)
