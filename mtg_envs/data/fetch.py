"""Getting the example data: download with checksums, or a local folder.

Two datasets (:data:`DATASETS`), both pinned to one commit of opensim-org/opensim-models
(CC BY 3.0):

* ``subject01``: OpenSim's gait10dof18musc walking example (credit: Ajay Seth, Delp et
  al. 1990, Anderson & Pandy 1999/2001, Yamaguchi & Zajac 1989, the OpenSim project);
* ``subject02-running``: the Hamner 2010 running example (credit: Hamner, Seth & Delp
  2010, J Biomech 43:2709; Delp et al. 1990; Holzbaur et al. 2005 for the arms; the
  OpenSim project); ``External_Loads.xml`` is saved as ``subject02_running_grf.xml``.

One setting chooses where they are read from: the environment variable
``MTG_ENVS_DATA`` names subject01's folder, and the other datasets are read from
folders beside it (``opensim-hamner2010-running``); without it they live in the user
cache (``$XDG_CACHE_HOME/mtg_envs/<folder>``, default ``~/.cache/...``), where
:func:`fetch` (``mtg-envs data fetch [--dataset NAME]``) downloads them. Every file is checked against
its size and sha256; a download is written to a temporary name and renamed only once
verified, and reading stops at the expected size (a server sending more is refused
without filling the disk), so a failed or corrupted download never leaves a file
behind; the temporary files of a download that was killed are removed by the next.
"""

from __future__ import annotations

import hashlib
import os
import sys
import tempfile

ENV_VAR = "MTG_ENVS_DATA"
COMMIT = "20a888b9655e73fb84963d6e03eee3752cf6074b"
BASE_URL = ("https://raw.githubusercontent.com/opensim-org/opensim-models/"
            f"{COMMIT}/Pipelines/Gait10dof18musc/OutputReference/")

#: file name -> (path under BASE_URL, sha256)
SUBJECT01 = {
    "subject01.osim": ("subject01.osim",
                       "e85ef0d31577f2d027b579a64f3455eb8b9887a024835ef6b9108bf023ecc468"),
    "gait10dof18musc.osim": ("gait10dof18musc.osim",
                             "8556e96f1aa453759e17bc446d81490b2fb8cae9e359087f116cc641248e90be"),
    "subject01_walk_IK.mot": ("IK/subject01_walk_IK.mot",
                              "10a3877abacf8c35049532d018b2bdfac7623234c8f1ce9f7a68f007f2c7c976"),
    "subject01_walk_ID.sto": ("ID/Results/subject01_walk_ID.sto",
                              "4cf120373352a471b6c67de69c7c631ede488ab71a0bc595008e441add9019df"),
    "subject01_walk_grf.mot": ("ExperimentalData/subject01_walk_grf.mot",
                               "c3b5b46c64e958832f402687c328ca0f6fe132ebd8ccdf613600c5422d4a2a81"),
    "subject01_walk_grf.xml": ("ExperimentalData/subject01_walk_grf.xml",
                               "307816039e06346094cb0b0d0d6d176935761c02c9fef34a17cfbd57a7882d22"),
    "subject01_walk.trc": ("ExperimentalData/subject01_walk.trc",
                           "b7ff1d0fee39a6b035f898b38c55d4f58ac3c941be5f83c3b4849e9bc5f9aad4"),
}


#: file name -> size in bytes (at the pinned commit)
SIZES = {'subject01.osim': 235647, 'gait10dof18musc.osim': 206511, 'subject01_walk_IK.mot': 28518, 'subject01_walk_ID.sto': 28532, 'subject01_walk_grf.mot': 223624, 'subject01_walk_grf.xml': 2764, 'subject01_walk.trc': 209181}

RUNNING_URL = ("https://raw.githubusercontent.com/opensim-org/opensim-models/"
               f"{COMMIT}/Pipelines/Hamner/")

#: file name -> (path under RUNNING_URL, sha256, size in bytes)
SUBJECT02_RUNNING = {
    "subject02_scaled.osim": (
        "outputReference/subject02_scaled.osim",
        "c5ed343ac70c0158f173e774eec795cf941265165554423b3ea7e0f1c1879dac", 721270),
    "subject02_running_ik.mot": (
        "outputReference/ResultsIK/subject02_running_ik.mot",
        "fcd9398cd940cf031163cd9568394c26a6ddc5ffc20940e80d6d3e6badc6821f", 387582),
    "subject02_running_grf.mot": (
        "subject02_running_grf.mot",
        "ccb32b05cf9078454293418fd5639640243200afa2f437c1cea4cf5ebe2d8580", 89709),
    "subject02_running_grf.xml": (
        "External_Loads.xml",
        "4a41d8e0a4d92a800fd1e254f0b24f3d32c29a26482953582a2d86cfd8e7782e", 2456),
}

#: dataset -> (folder name, default base URL, {file: (path under the URL, sha256, size)})
DATASETS = {
    "subject01": ("opensim-gait10dof18musc", BASE_URL,
                  {n: (rel, digest, SIZES[n]) for n, (rel, digest) in SUBJECT01.items()}),
    "subject02-running": ("opensim-hamner2010-running", RUNNING_URL, SUBJECT02_RUNNING),
}


class ChecksumError(RuntimeError):
    """A file's sha256 (or size) differs from the pinned one."""


class FetchError(RuntimeError):
    """A download failed (no network, HTTP error): the message names the URL and file."""


class DataNotFoundError(FileNotFoundError):
    """The data folder lacks a file; the message says how to get it."""


def _dataset(name):
    if name not in DATASETS:
        raise KeyError(f"unknown dataset {name!r}; known: {sorted(DATASETS)}")
    return DATASETS[name]


def cache_dir(dataset: str = "subject01") -> str:
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(root, "mtg_envs", _dataset(dataset)[0])


def data_dir(dataset: str = "subject01") -> str:
    """The folder a dataset is read from: ``$MTG_ENVS_DATA`` (subject01's folder; the
    others beside it) if set, else the cache."""
    folder = _dataset(dataset)[0]
    path = os.environ.get(ENV_VAR)
    if path:
        if not os.path.isdir(path):
            raise DataNotFoundError(f"{ENV_VAR}={path!r} is not a folder")
        path = os.path.abspath(path)
        return path if dataset == "subject01" else os.path.join(os.path.dirname(path), folder)
    return cache_dir(dataset)


def _dataset_of(name):
    for dataset, (_, _, files) in DATASETS.items():
        if name in files:
            return dataset
    known = sorted(n for _, _, files in DATASETS.values() for n in files)
    raise KeyError(f"unknown data file {name!r}; known: {known}")


def sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def data_path(name: str, verify: bool = True) -> str:
    """Absolute path of one example file (any dataset) in its :func:`data_dir`, checksum
    verified."""
    dataset = _dataset_of(name)
    digest = DATASETS[dataset][2][name][1]
    path = os.path.join(data_dir(dataset), name)
    if not os.path.isfile(path):
        if os.environ.get(ENV_VAR):
            how = (f"the folder {ENV_VAR} names" if dataset == "subject01" else
                   f"the folder beside the one {ENV_VAR} names")
        else:
            flag = "" if dataset == "subject01" else f" --dataset {dataset}"
            how = (f"the cache; run `mtg-envs data fetch{flag}` (or set {ENV_VAR} to a "
                   "folder that holds the files)")
        raise DataNotFoundError(f"{name} is not in {os.path.dirname(path)} ({how})")
    if verify:
        got = sha256(path)
        if got != digest:
            raise ChecksumError(f"{path}: sha256 {got} differs from the pinned "
                                f"{digest}; the file is not the published one")
    return path


def fetch(dest: str | None = None, base_url: str | None = None, names=None, force=False,
          progress=True, dataset: str = "subject01") -> dict:
    """Download a dataset's files into ``dest`` (default: the cache); return their paths.

    Files already present with the right checksum are kept (unless ``force``).
    Raises :class:`ChecksumError` (and leaves no file) if a download does not match.
    """
    _, default_url, files = _dataset(dataset)
    base_url = base_url or default_url
    dest = dest or cache_dir(dataset)
    names = list(files) if names is None else list(names)
    unknown = [n for n in names if n not in files]
    if unknown:
        raise KeyError(f"{unknown} are not files of the dataset {dataset!r}: {sorted(files)}")
    os.makedirs(dest, exist_ok=True)
    out = {}
    for i, name in enumerate(names, 1):
        rel, digest, size = files[name]
        path = os.path.join(dest, name)
        if not force and os.path.isfile(path) and sha256(path) == digest:
            if progress:
                print(f"[{i}/{len(names)}] {name}: present, checksum ok", file=sys.stderr)
            out[name] = path
            continue
        url = base_url.rstrip("/") + "/" + rel
        if progress:
            print(f"[{i}/{len(names)}] {name}: downloading {url}", file=sys.stderr)
        _remove_stale_temporaries(dest, name)
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=TMP_SUFFIX, dir=dest)
        try:
            _download(url, fd, name, digest, size)
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
        out[name] = path
    return out


TMP_SUFFIX = ".part"


def _remove_stale_temporaries(dest, name):
    """Temporary files of earlier, killed downloads of ``name`` (ours, by their name)."""
    for f in os.listdir(dest):
        if f.startswith(f".{name}.") and f.endswith(TMP_SUFFIX):
            try:
                os.remove(os.path.join(dest, f))
            except OSError:
                pass


def _download(url, fd, name, digest, size):
    """Write ``url`` to the open file ``fd``, reading at most ``size + 1`` bytes."""
    import urllib.error
    import urllib.request

    h = hashlib.sha256()
    got = 0
    try:
        with os.fdopen(fd, "wb") as f, urllib.request.urlopen(url, timeout=60) as r:
            while True:
                chunk = r.read(min(1 << 16, size + 1 - got))
                if not chunk:
                    break
                got += len(chunk)
                if got > size:
                    raise ChecksumError(f"{url}: the server sent more than the {size} bytes "
                                        f"of {name}; stopped reading, nothing was saved")
                h.update(chunk)
                f.write(chunk)
    except urllib.error.HTTPError as e:
        raise FetchError(f"downloading {name} from {url} failed: HTTP {e.code} {e.reason}") \
            from None
    except (urllib.error.URLError, OSError) as e:
        reason = getattr(e, "reason", e)
        raise FetchError(f"downloading {name} from {url} failed: {reason} (offline? a mirror "
                         "can be given with --base-url)") from None
    if got != size:
        raise ChecksumError(f"{url}: got {got} bytes of {name}, expected {size}; nothing was "
                            "saved")
    if h.hexdigest() != digest:
        raise ChecksumError(f"{url}: sha256 {h.hexdigest()} differs from the pinned "
                            f"{digest}; nothing was saved")


def subject01_trial(cutoff=6.0, threshold=20.0):
    """The subject01 walking trial (coordinates, GRF, OpenSim ID) from :func:`data_dir`."""
    from .trial import GaitTrial

    return GaitTrial.from_files(data_path("subject01_walk_IK.mot"),
                                data_path("subject01_walk_grf.mot"),
                                data_path("subject01_walk_grf.xml"),
                                data_path("subject01_walk_ID.sto"),
                                cutoff=cutoff, threshold=threshold, name="subject01_walk")


def subject02_running_trial(cutoff=6.0, threshold=20.0):
    """The subject02 running trial (Hamner 2010; no ID file: the library's own ID)."""
    from .trial import GaitTrial

    return GaitTrial.from_files(data_path("subject02_running_ik.mot"),
                                data_path("subject02_running_grf.mot"),
                                data_path("subject02_running_grf.xml"),
                                cutoff=cutoff, threshold=threshold, name="subject02_running")
