"""Feature conformance against observations recorded from the real HFO server: every shared feature
file must PASS (README section 2), and the judge must catch a corrupted record."""

import glob
import json
import os

import pytest

from jaxsoccer.conformance import features as fc

HERE = os.path.dirname(os.path.abspath(__file__))
VENDORED = os.path.join(HERE, "data", "conformance", "features")
SHARED = os.path.join(os.environ.get("JAXSOCCER_CONFORMANCE_DIR", os.path.join(HERE, "..", "..", "shared", "conformance")), "features")


def _files():
    out = []
    for d in (SHARED, VENDORED):
        if os.path.isdir(d):
            out += sorted(glob.glob(os.path.join(d, "*.jsonl")))
    return out


FILES = _files()
VENDORED_FILES = sorted(glob.glob(os.path.join(VENDORED, "*.jsonl")))


def _id(path):
    return ("shared/" if os.path.abspath(path).startswith(os.path.abspath(SHARED)) else "vendored/") + os.path.basename(path)


def test_files_found():
    assert len(VENDORED_FILES) >= 6
    sets = {fc.load_records(f)[0]["feature_set"] for f in VENDORED_FILES}
    assert sets == {"high_level", "low_level"}


@pytest.mark.parametrize("path", FILES, ids=[_id(f) for f in FILES])
def test_recorded_feature_file_passes(path):
    r = fc.judge_file(path)
    assert r["passed"], {k: r[k] for k in ("file", "share", "failing")}
    assert r["records"] > 0 and r["counted"] >= r["records"] - r["first_of_trial"] - r["frozen_ambiguity"]
    # every failing record is a known first-of-trial lag case (the spec followed exactly)
    assert all(f["first_of_trial"] or f["frozen_ambiguity"] for f in r["failing"]), r["failing"]
    n = r["num_features"]
    assert len(r["per_feature_max_error"]) == n and r["last_action_index"] == (n - 2 if r["feature_set"] == "high_level" else n - 1)
    # the last-action entry is reported, not compared: the first of every later trial is -1
    assert all(d["first_of_trial"] or d["cycle"] > 1 for d in r["last_action_negative"])


def _write(tmp_path, name, recs):
    p = tmp_path / name
    with open(p, "w") as f:
        for r in recs:
            f.write(json.dumps(r) + "\n")
    return str(p)


def test_corrupted_records_are_reported(tmp_path, capsys):
    src = next(f for f in VENDORED_FILES if os.path.basename(f).startswith("low_level_2v2"))
    recs = fc.load_records(src)
    first = fc.first_of_trial(recs)
    idx = [i for i in range(len(recs)) if not first[i]]
    # one record with a wrong teammate-block proximity: listed as failing, the file still passes
    one = json.loads(json.dumps(recs))
    k = idx[5]
    one[k]["features"][60] += 0.01
    r = fc.judge_file(_write(tmp_path, "one_bad.jsonl", one))
    assert r["passed"] and r["matching"] == r["counted"] - 1
    assert [(f["episode"], f["cycle"], f["features"]) for f in r["failing"] if not f["first_of_trial"]] == [(recs[k]["episode"], recs[k]["cycle"], [60])]
    # 5 % of the records with a wrong ball speed: the file fails and run() lists them
    many = json.loads(json.dumps(recs))
    bad = idx[:: max(1, len(idx) // 3)][:3]
    for i in bad:
        many[i]["features"][55] = -many[i]["features"][55] - 0.5
    ok, rep = fc.run([_write(tmp_path, "many_bad.jsonl", many)])
    out = capsys.readouterr().out
    assert not ok and not rep[0]["passed"] and rep[0]["worst_feature"] == 55
    assert "FAIL" in out
    for i in bad:
        assert f"failing episode {recs[i]['episode']} cycle {recs[i]['cycle']}" in out
    # a wrong feature count is an error naming the record, not a crash of the whole run
    short = json.loads(json.dumps(recs[:3]))
    short[1]["features"] = short[1]["features"][:-1]
    ok, rep = fc.run([_write(tmp_path, "short.jsonl", short)])
    assert not ok and "features" in rep[0]["error"]
