import numpy as np
import pandas as pd
import pytest

from lubdyn.io import SampleTable, export_parquet, read_table

COLS = ["step", "strain", "eta_r", "N1"]


def _batch(rng, steps):
    steps = np.asarray(steps)
    return {"step": steps, "strain": steps * 1e-3, "eta_r": rng.standard_normal(steps.size) * 1e3,
            "N1": rng.standard_normal(steps.size) / 7.0}


def test_round_trip_bit_exact(tmp_path):
    rng = np.random.default_rng(1)
    path = tmp_path / "s.csv"
    t = SampleTable(path, COLS)
    b1, b2 = _batch(rng, [0, 10, 20]), _batch(rng, [30, 40])
    b2["N1"][0] = np.nan
    b2["eta_r"][1] = -0.0
    b1["eta_r"][0] = 5e-324  # smallest subnormal
    assert t.append(b1) == 3
    assert t.append(pd.DataFrame(b2)) == 2
    df = read_table(path)
    assert list(df.columns) == COLS
    assert df["step"].tolist() == [0, 10, 20, 30, 40]
    for c in ["strain", "eta_r", "N1"]:
        expect = np.concatenate([b1[c], b2[c]])
        got = df[c].to_numpy(np.float64)
        assert got.dtype == np.float64
        assert np.array_equal(got.view(np.int64)[~np.isnan(expect)],
                              expect.view(np.int64)[~np.isnan(expect)])
    assert np.isnan(df["N1"].iloc[3])
    assert np.signbit(df["eta_r"].iloc[4])


def test_header_once_and_reopen(tmp_path):
    path = tmp_path / "s.csv"
    SampleTable(path, COLS).append({"step": 1, "strain": 0.1, "eta_r": 2.0, "N1": 0.0})
    SampleTable(path, COLS).append({"step": 2, "strain": 0.2, "eta_r": 3.0})  # N1 missing -> NaN
    text = path.read_text()
    assert text.count("step,strain") == 1
    df = read_table(path)
    assert len(df) == 2 and np.isnan(df["N1"].iloc[1])
    with pytest.raises(ValueError):
        SampleTable(path, ["step", "other"])
    with pytest.raises(ValueError):
        SampleTable(path, COLS).append({"bogus": 1})


def test_partial_last_line(tmp_path):
    rng = np.random.default_rng(2)
    path = tmp_path / "s.csv"
    SampleTable(path, COLS).append(_batch(rng, [0, 1, 2]))
    with open(path, "a") as fh:
        fh.write("3,0.003,1.2345")  # crash in the middle of a row
    df = read_table(path)
    assert df["step"].tolist() == [0, 1, 2]
    # reopening repairs the file so that new rows start on a fresh line
    t = SampleTable(path, COLS)
    t.append(_batch(rng, [3]))
    assert read_table(path)["step"].tolist() == [0, 1, 2, 3]


def test_truncate_after(tmp_path):
    rng = np.random.default_rng(3)
    path = tmp_path / "s.csv"
    t = SampleTable(path, COLS)
    t.append(_batch(rng, np.arange(0, 100, 10)))
    before = read_table(path)
    with open(path, "a") as fh:
        fh.write("100,0.1,")
    assert t.truncate_after(45) == 5
    df = read_table(path)
    assert df["step"].tolist() == [0, 10, 20, 30, 40]
    pd.testing.assert_frame_equal(df, before.iloc[:5])
    assert path.read_bytes().endswith(b"\n")
    t.append(_batch(rng, [50]))
    assert read_table(path)["step"].tolist() == [0, 10, 20, 30, 40, 50]


def test_export_parquet(tmp_path):
    rng = np.random.default_rng(4)
    path = tmp_path / "s.csv"
    SampleTable(path, COLS).append(_batch(rng, [0, 1]))
    out = tmp_path / "s.parquet"
    assert export_parquet(path, out) is True
    pd.testing.assert_frame_equal(pd.read_parquet(out), read_table(path))
