"""Results files (issue 8): a format version and a schema check on load; every defect is a
`ResultsFormatError` naming the file and what is wrong; saving is atomic."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest
from helpers.reference import build_reference

from diagrams import Results, ResultsFormatError, Simulator
from diagrams.results import FORMAT, FORMAT_VERSION


@pytest.fixture(scope="module")
def res():
    return Simulator(build_reference(), log=["plant.y", "sensor.y"]).run(0.2)


@pytest.fixture
def saved(tmp_path, res):
    return res.save(tmp_path / "good.npz")


def _rewrite(path, head=None, drop=(), add=None):
    """Rewrite a saved file with its header changed, members dropped or added."""
    with zipfile.ZipFile(path) as z:
        members = {n: z.read(n) for n in z.namelist()}
    out = path.with_name("edited.npz")
    with zipfile.ZipFile(out, "w") as z:
        for name, data in members.items():
            if name == "__head__.npy" and head is not None:
                h = json.loads(str(np.load(path)["__head__"]))
                head(h)
                import io
                buf = io.BytesIO()
                np.save(buf, np.array(json.dumps(h)))
                data = buf.getvalue()
            if name[:-4] not in drop:
                z.writestr(name, data)
        for name, arr in (add or {}).items():
            import io
            buf = io.BytesIO()
            np.save(buf, arr)
            z.writestr(name + ".npy", buf.getvalue())
    return out


def test_round_trip_carries_the_format_version(saved, res):
    with np.load(saved) as z:
        head = json.loads(str(z["__head__"]))
    assert head["format"] == FORMAT and head["version"] == FORMAT_VERSION
    assert head["signals"]["plant.y"] == {"shape": [401, 2], "dtype": "<f8"}
    back = Results.load(saved)
    assert back.names == res.names and np.array_equal(back["plant.y"], res["plant.y"])


def test_truncated_file(saved):
    data = saved.read_bytes()
    saved.write_bytes(data[: len(data) // 2])
    with pytest.raises(ResultsFormatError, match=r"good.npz: unreadable .*truncated"):
        Results.load(saved)


def test_bad_crc(saved):
    data = bytearray(saved.read_bytes())
    with zipfile.ZipFile(saved) as z:
        info = z.getinfo("sig:plant.y.npy")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra) + 20
    data[start] ^= 0xFF  # one byte of the compressed signal
    saved.write_bytes(bytes(data))
    with pytest.raises(ResultsFormatError, match=r"good.npz: unreadable"):
        Results.load(saved)


def test_other_version_header(saved):
    bad = _rewrite(saved, head=lambda h: h.update(version=2))
    with pytest.raises(ResultsFormatError, match=r"edited.npz: format version 2; this smcosim "
                                                 r"reads version 1"):
        Results.load(bad)


def test_header_of_an_older_smcosim(saved):
    def old(h):
        for k in ("format", "version", "signals", "aliases"):
            h.pop(k)
        h["base"] = ["1", "2000"]
    with pytest.raises(ResultsFormatError, match=r"edited.npz: the header does not say format"):
        Results.load(_rewrite(saved, head=old))


def test_missing_signal(saved):
    bad = _rewrite(saved, drop=("sig:sensor.y",))
    with pytest.raises(ResultsFormatError, match=r"signal 'sensor.y' is in the header but missing"):
        Results.load(bad)


def test_doubled_strides(saved):
    bad = _rewrite(saved, head=lambda h: h["strides"].update({k: 2 * v for k, v in
                                                               h["strides"].items()}))
    with pytest.raises(ResultsFormatError, match=r"signal 'plant.y' has 401 samples every 2 "
                                                 r"ticks, more than the run's 401 ticks"):
        Results.load(bad)


def test_shape_not_the_headers(saved):
    bad = _rewrite(saved, drop=("sig:plant.y",), add={"sig:plant.y": np.zeros((401, 3))})
    with pytest.raises(ResultsFormatError, match=r"'plant.y' has shape \(401, 3\).*header says "
                                                 r"\(401, 2\)"):
        Results.load(bad)


def test_array_not_in_the_header(saved):
    bad = _rewrite(saved, add={"sig:extra.y": np.zeros(3)})
    with pytest.raises(ResultsFormatError, match=r"arrays not in the header: \['sig:extra.y'\]"):
        Results.load(bad)


def test_header_only_file(saved):
    bad = _rewrite(saved, drop=("sig:plant.y", "sig:sensor.y"))
    with pytest.raises(ResultsFormatError, match=r"signal 'plant.y' is in the header but missing"):
        Results.load(bad)


def test_no_header_and_not_a_zip(tmp_path, saved):
    bad = _rewrite(saved, drop=("__head__",))
    with pytest.raises(ResultsFormatError, match=r"edited.npz: no header"):
        Results.load(bad)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a results file at all")
    with pytest.raises(ResultsFormatError, match=r"junk.npz: unreadable"):
        Results.load(junk)
    with pytest.raises(FileNotFoundError, match="nope.npz"):
        Results.load(tmp_path / "nope.npz")


def test_interrupted_save_leaves_the_old_file_whole(tmp_path, res, monkeypatch):
    path = res.save(tmp_path / "run.npz")
    before = path.read_bytes()

    def dies(f, **arrays):
        f.write(b"PK\x03\x04 half a file")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez_compressed", dies)
    with pytest.raises(KeyboardInterrupt):
        res.save(path)
    assert path.read_bytes() == before  # the old complete file, untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]  # no temp file left
    monkeypatch.undo()
    assert Results.load(path).names == res.names
