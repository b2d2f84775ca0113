"""The sur-eval/1 results file: round trip, validation errors, atomic writes."""

import json
import os

import pytest
from test_eval_support import synthetic_results

from eval.aggregate import aggregate, per_scenario
from eval.atomic import atomic_open, atomic_write
from eval.metrics import aggregate_keys
from eval.results import ADDED_METRICS, SCHEMA, ResultsError, read_results, write_results


@pytest.fixture(scope="module")
def results():
    return synthetic_results("test-constant", ("table3", "pool_tracking"), episodes=3)


def test_round_trip(tmp_path, results):
    path = write_results(tmp_path / "r.json", results)
    data = json.loads(path.read_text())
    assert data["schema"] == SCHEMA
    assert {"policy", "scenario", "episodes", "aggregate", "meta"} <= set(data)
    ep = data["episodes"][0]
    for key in ("scenario", "seed", "success", "collisions", "path_length_m", "time_s",
                "max_error_m"):
        assert key in ep
    assert set(data["aggregate"]["max_error_m"]) >= {"mean", "iqm", "ci95"}
    assert {"python", "numpy", "numba", "gymnasium", "sb3", "torch", "sur_gym"} <= set(
        data["meta"]["versions"])
    assert {"sha", "dirty"} == set(data["meta"]["commit"])
    assert {"cpu_count", "cpu_model", "platform"} <= set(data["meta"]["hardware"])
    back = read_results(path)
    assert back.model_dump() == results.model_dump()
    assert list(back.per_scenario) == ["table3", "pool_tracking"]


def test_nan_is_stored_as_null_and_read_back(tmp_path, results):
    data = json.loads(write_results(tmp_path / "r.json", results).read_text())
    # the last episode of each scenario fails: its length is excluded; n counts successes
    assert data["aggregate"]["path_length_m"]["n"] == 4
    data["episodes"][0]["max_tracking_error_m"] = None
    # the aggregates must follow the episodes (an edit of one alone is refused)
    data["aggregate"] = aggregate(data["episodes"], 100).model_dump()
    data["per_scenario"] = {k: v.model_dump()
                            for k, v in per_scenario(data["episodes"], 100).items()}
    (tmp_path / "n.json").write_text(json.dumps(data))
    assert read_results(tmp_path / "n.json").episodes[0].max_tracking_error_m is None
    assert "NaN" not in (tmp_path / "r.json").read_text()


def _write(tmp_path, data, name="bad.json"):
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else json.dumps(data))
    return p


@pytest.mark.parametrize("mutate, expected", [
    (lambda d: d["episodes"][1].pop("seed"), "episodes[1].seed: required field is missing"),
    (lambda d: d["episodes"][0].update(max_error_m="far"), "episodes[0].max_error_m"),
    (lambda d: d["aggregate"].update(bogus=1), "aggregate.bogus: unknown key"),
    (lambda d: d["aggregate"]["time_s"].update(ci95=[1.0]), "aggregate.time_s.ci95"),
    (lambda d: d.pop("meta"), "meta: required field is missing"),
    # the last episode of each scenario fails: it cannot have stayed on the path
    (lambda d: d["episodes"][2].update(on_path=True), "episodes[2]: on_path without success"),
    (lambda d: d["aggregate"].update(on_path_rate=0.0), "aggregate.on_path_rate: says 0.0"),
])
def test_malformed_file_names_the_field(tmp_path, results, mutate, expected):
    data = json.loads(results.model_dump_json(by_alias=True))
    mutate(data)
    with pytest.raises(ResultsError) as err:
        read_results(_write(tmp_path, data))
    assert expected in str(err.value)
    assert "bad.json" in str(err.value)


def old_file_data(results) -> dict:
    """``results`` as JSON without the metrics added to sur-eval/1 since its first files."""
    data = json.loads(results.model_dump_json(by_alias=True))
    for name in ADDED_METRICS:
        for ep in data["episodes"]:
            del ep[name]
        for agg in (data["aggregate"], *data["per_scenario"].values()):
            for key in aggregate_keys(name):
                del agg[key]
    return data


def test_files_from_before_the_added_metrics_still_validate(tmp_path, results):
    assert "on_path" in ADDED_METRICS
    old = read_results(_write(tmp_path, old_file_data(results), "old.json"))
    assert old.episodes[0].max_ideal_error_m is None
    assert old.aggregate.rms_ideal_error_m is None
    assert old.episodes[0].on_path is None
    assert old.aggregate.on_path_rate is None and old.aggregate.on_path_ci95 is None
    assert old.aggregate.max_error_m == results.aggregate.max_error_m
    assert old.aggregate.success_rate == results.aggregate.success_rate
    # re-aggregating old episodes leaves the missing rate unknown, not 0
    again = aggregate(old.episodes, 100)
    assert again.on_path_rate is None and again.success_rate == old.aggregate.success_rate
    # ... and files written now hold them
    data = json.loads(results.model_dump_json(by_alias=True))
    assert all(name in data_ep for data_ep in data["episodes"] for name in ADDED_METRICS)
    assert data["aggregate"]["on_path_rate"] is not None


def test_wrong_schema_not_json_not_an_object(tmp_path, results):
    data = json.loads(results.model_dump_json(by_alias=True))
    data["schema"] = "sur-eval/2"
    with pytest.raises(ResultsError, match="schema 'sur-eval/2'.*reads \"sur-eval/1\""):
        read_results(_write(tmp_path, data))
    with pytest.raises(ResultsError, match="not valid JSON: line 1"):
        read_results(_write(tmp_path, '{"schema": "sur-eval/1",'))
    with pytest.raises(ResultsError, match="expected a JSON object"):
        read_results(_write(tmp_path, "[1, 2]"))
    with pytest.raises(ResultsError, match="cannot read the file"):
        read_results(tmp_path / "missing.json")


def test_atomic_write_leaves_no_half_written_file(tmp_path):
    target = tmp_path / "out.json"
    with pytest.raises(RuntimeError), atomic_open(target) as f:
        f.write('{"schema": "sur-eval/1", "episodes": [')
        raise RuntimeError("writer failed half way")
    assert not target.exists()
    atomic_write(target, "old complete content\n")
    with pytest.raises(RuntimeError), atomic_open(target) as f:
        f.write("partial")
        raise RuntimeError("writer failed half way")
    assert target.read_text() == "old complete content\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]  # no temp file left


def test_write_results_failure_keeps_the_old_file(tmp_path, results, monkeypatch):
    path = write_results(tmp_path / "r.json", results)
    before = path.read_text()

    def disk_full(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", disk_full)  # fails after the data went to the temp file
    with pytest.raises(OSError, match="No space"):
        write_results(path, synthetic_results("other", ("table3",), episodes=2))
    monkeypatch.undo()
    assert path.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]
