"""Sweep specifications (TOML, one-line errors) and sweeps run into a store (local executor)."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import pytest

from foamshear.workflow.store import Store
from foamshear.workflow.sweep import (
    StatePoint,
    SweepError,
    SweepSpec,
    collect,
    estimate_cost,
    expand,
    load_spec,
    run_sweep,
    sweep_status,
)

#: A tiny system: N_t = 80 (≈ 60 interior bubbles, 3 bins), one short cycle per point.
TINY = {
    "n_total": 80,
    "phi": 0.86,
    "damping": 2.0,
    "oscillatory": {"omega": [0.2, 0.4], "cycles": 2, "transient_cycles": 0, "n_phase": 16},
}


# ------------------------------------------------------------------------------ specification
def test_flat_keys_tables_ranges_and_grids_expand_to_the_product() -> None:
    spec = SweepSpec.from_dict(
        {
            "n_total": 80,
            "phi": [0.86, 0.88],
            "damping": 2.0,
            "oscillatory": {"omega": {"start": 0.01, "stop": 1.0, "num": 3}, "cycles": 2},
            "steady": {"shear_rate": {"start": 0.1, "stop": 0.3, "num": 3, "spacing": "linear"}},
        }
    )
    pts = expand(spec)
    osc = [p for p in pts if p.protocol == "oscillatory"]
    steady = [p for p in pts if p.protocol == "steady"]
    assert len(osc) == 6 and len(steady) == 6
    assert sorted({p.run.omega for p in osc}) == pytest.approx([0.01, 0.1, 1.0])
    assert sorted({p.run.shear_rate for p in steady}) == pytest.approx([0.1, 0.2, 0.3])
    assert {p.run.damping for p in pts} == {2.0} and {p.run.cycles for p in osc} == {2}
    assert len({p.packing_key for p in pts}) == 2  # one packing per phi, shared by all its runs


def test_cost_counts_steps_with_the_protocols_step_margin() -> None:
    from foamshear.engine.simulation import DT_SAFETY

    t = 2 * np.pi / 0.01  # one cycle at ω = 0.01 and a steady run of the same length
    spec = SweepSpec.from_dict(
        {
            "n_total": 80,
            "damping": [1.0, 2.0],
            "oscillatory": {"omega": [0.01, 0.1], "cycles": 1, "transient_cycles": 0},
            "steady": {"shear_rate": 0.5 / t, "strain": 0.5, "min_time": 1.0},
        }
    )
    cost = {(p.protocol, p.run.damping, getattr(p.run, "omega", None)): estimate_cost(p)
            for p in expand(spec)}  # fmt: skip
    assert cost["oscillatory", 2.0, 0.01] == pytest.approx(10 * cost["oscillatory", 2.0, 0.1])
    assert cost["oscillatory", 2.0, 0.01] == pytest.approx(2 * cost["oscillatory", 1.0, 0.01])
    ratio = DT_SAFETY["oscillatory"] / DT_SAFETY["steady"]  # same time, smaller steady step
    assert cost["steady", 2.0, None] == pytest.approx(ratio * cost["oscillatory", 2.0, 0.01])


def test_grids_are_a_union_without_duplicates_and_override_the_top() -> None:
    spec = SweepSpec.from_dict(
        {
            "n_total": 80,
            "oscillatory": {"omega": [0.1, 0.2]},
            "steady": {"shear_rate": 0.01},
            "grid": [
                {"phi": 0.86, "damping": [1.0, 2.0]},
                {"phi": [0.86, 0.9], "damping": 2.0, "protocol": "oscillatory"},
            ],
        }
    )
    pts = expand(spec)
    # grid 0: 2 b* x (2 omega + 1 rate) = 6; grid 1: 2 phi x 2 omega = 4, of which 2 repeat grid 0
    assert len(pts) == 8
    assert len({p.key for p in pts}) == 8
    assert sum(p.protocol == "steady" for p in pts) == 2


def test_defaults_are_part_of_the_key_and_round_trip_through_toml() -> None:
    explicit = SweepSpec.from_dict(
        {**TINY, "oscillatory": {**TINY["oscillatory"], "amplitude": 0.8}}
    )
    implicit = SweepSpec.from_dict(TINY)
    assert [p.key for p in expand(explicit)] == [p.key for p in expand(implicit)]
    again = SweepSpec.from_dict(tomllib.loads(implicit.to_toml()))
    assert [p.key for p in expand(again)] == [p.key for p in expand(implicit)]
    p = expand(implicit)[0]
    assert StatePoint.from_params(json.loads(json.dumps(p.params()))).key == p.key


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        ({**TINY, "omgea": 0.1}, "unknown key 'omgea'"),
        (
            {**TINY, "oscillatory": {"omega": 0.1, "cycle": 2}},
            "unknown key 'cycle' in [oscillatory]",
        ),
        ({**TINY, "packing": {"phi": 0.9}}, "phi is given twice"),
        ({**TINY, "oscillatory": {"omega": []}}, "oscillatory.omega: empty list"),
        ({**TINY, "oscillatory": {"omega": {"start": 0.1, "stop": 1, "num": 0}}}, "empty range"),
        ({**TINY, "oscillatory": {"omega": {"start": 0, "stop": 1, "num": 3}}}, "start > 0"),
        ({**TINY, "oscillatory": {"omega": [0.1, -0.2]}}, "oscillatory.omega = -0.2"),
        ({**TINY, "phi": 1.2}, "packing.phi = 1.2"),
        ({**TINY, "oscillatory": {"omega": 0.1, "cycles": 0}}, "oscillatory.cycles = 0"),
        ({"n_total": 80}, "no protocol"),
        ({**TINY, "protocol": "creep"}, "'creep' is not a protocol"),
        ({**TINY, "shear_rate": 0.1}, "shear_rate is a key of the steady runs"),
        ({**TINY, "oscillatory": {"omega": [0.1, 0.1]}}, "repeats a value"),
    ],
)
def test_bad_specifications_are_one_line_errors_naming_the_key(raw, message) -> None:
    with pytest.raises(SweepError) as info:
        SweepSpec.from_dict(raw)
    text = str(info.value)
    assert message in text and "\n" not in text


def test_load_spec_reads_toml_and_reports_bad_files(tmp_path) -> None:
    path = tmp_path / "s.toml"
    path.write_text(SweepSpec.from_dict(TINY).to_toml())
    assert len(expand(load_spec(path))) == 2
    with pytest.raises(SweepError, match="does not exist"):
        load_spec(tmp_path / "nope.toml")
    path.write_text("omega = [")
    with pytest.raises(SweepError, match="not valid TOML"):
        load_spec(path)


# ------------------------------------------------------------------------------ running
@pytest.fixture(scope="module")
def done_sweep(tmp_path_factory):
    """A tiny sweep (2 ω x 2 φ + 2 steady rates), run once into a store with the local executor."""
    spec = SweepSpec.from_dict(
        {
            **TINY,
            "phi": [0.86, 0.9],
            "steady": {"shear_rate": [0.01, 0.02], "strain": 0.5, "min_time": 20, "n_samples": 40},
        }
    )
    root = tmp_path_factory.mktemp("sweep") / "store"
    seen: list[tuple[int, int, str]] = []
    result = run_sweep(
        spec, root, executor="local", progress=lambda i, n, r: seen.append((i, n, r["status"]))
    )
    return spec, root, result, seen


def test_every_point_gets_a_complete_record_of_plain_files(done_sweep) -> None:
    spec, root, result, seen = done_sweep
    pts = expand(spec)
    assert len(result.completed) == len(pts) == 8 and not result.failed
    assert [s[0] for s in seen] == list(range(1, 9)) and {s[1] for s in seen} == {8}
    store = Store(root)
    for p in pts:
        assert store.status(p.key) == "complete"
        names = {f.name for f in store.record_dir(p.key).iterdir()}
        assert names == {
            "run.nc",
            "analysis.json",
            "params.json",
            "provenance.json",
            "MANIFEST.json",
        }
        prov = store.read_json(p.key, "provenance.json")
        assert prov["foamshear_version"] and prov["seed"] == 0 and prov["steps"] > 0
    suffixes = {f.suffix for f in root.rglob("*") if f.is_file()}
    assert suffixes <= {".nc", ".json", ".gsd"}  # never a pickle
    assert store.summary("packings")["complete"] == 2


def test_collect_indexes_by_the_swept_parameters(done_sweep) -> None:
    spec, root, _, _ = done_sweep
    ds = collect(expand(spec), root)
    assert ds["Delta"].dims == ("phi", "omega")
    assert ds["stress_wall"].dims == ("phi", "shear_rate")
    assert list(ds["omega"].values) == [0.2, 0.4] and list(ds["phi"].values) == [0.86, 0.9]
    assert (ds["oscillatory_status"].values == "complete").all()
    store = Store(root)
    p = next(q for q in expand(spec) if q.protocol == "oscillatory")
    a = store.read_json(p.key, "analysis.json")
    got = float(ds["Delta"].sel(phi=p.packing.phi, omega=p.run.omega))
    assert got == a["total_phase"]["Delta"]
    prof = ds["profile"].sel(phi=p.packing.phi, omega=p.run.omega).values
    assert np.isfinite(a["profile"]["profile"]).all()  # the second cycle's peak: measured
    assert np.allclose(prof[np.isfinite(prof)], a["profile"]["profile"])


def test_a_second_run_skips_complete_and_recomputes_a_corrupt_record(done_sweep) -> None:
    spec, root, _, _ = done_sweep
    store = Store(root)
    pts = expand(spec)
    before = {p.key: store.read_json(p.key, "provenance.json")["finished"] for p in pts}
    victim = pts[0].key
    nc = store.record_dir(victim) / "run.nc"
    data = bytearray(nc.read_bytes())
    data[len(data) // 2] ^= 0xFF
    nc.write_bytes(bytes(data))
    assert store.status(victim) == "corrupt"
    assert sweep_status(root, spec)["counts"]["corrupt"] == 1
    again = run_sweep(spec, root, executor="local")
    assert [r["key"] for r in again.results] == [victim] and len(again.skipped) == 7
    after = {p.key: store.read_json(p.key, "provenance.json")["finished"] for p in pts}
    assert after[victim] > before[victim]
    assert all(after[k] == before[k] for k in before if k != victim)
    assert sweep_status(root, spec)["counts"] == {
        "complete": 8,
        "failed": 0,
        "corrupt": 0,
        "missing": 0,
    }


def test_a_failing_point_is_recorded_with_its_error_and_the_others_complete(tmp_path) -> None:
    spec = SweepSpec.from_dict(
        {
            "n_total": 80,
            "phi": 0.86,
            "oscillatory": {"cycles": 1, "transient_cycles": 0, "n_phase": 16},
            "grid": [{"omega": [0.2, 0.4]}, {"omega": 0.3, "dt": 5.0}],  # dt far above the limit
        }
    )
    result = run_sweep(spec, tmp_path / "s", executor="local")
    assert len(result.completed) == 2 and len(result.failed) == 1
    bad = result.failed[0]
    assert "dt=5 is unstable" in bad["error"]
    store = Store(tmp_path / "s")
    assert store.status(bad["key"]) == "failed"
    err = store.error(bad["key"])
    assert "Traceback" in err["traceback"] and err["type"] == "ValueError"
    status = sweep_status(store, spec)
    assert status["counts"]["failed"] == 1 and "dt=5" in status["failed"][0]["error"]
    ds = collect(expand(spec), store)
    assert set(ds["Delta"].dims) == {"omega", "dt"}  # dt is swept: None (the default) and 5
    assert np.isnan(ds["Delta"].sel(omega=0.3, dt=5.0))
    assert ds["oscillatory_status"].sel(omega=0.3, dt=5.0) == "failed"
    assert np.isfinite(ds["Delta"].isel(dt=0).sel(omega=[0.2, 0.4])).all()
    # without retry the failure stays; with retry it is run (and fails) again
    assert run_sweep(spec, store, executor="local", retry_failed=False).results == []
    assert len(run_sweep(spec, store, executor="local").failed) == 1


def test_bad_run_options_are_one_line_errors(tmp_path) -> None:
    spec = SweepSpec.from_dict(TINY)
    with pytest.raises(ValueError, match="executor="):
        run_sweep(spec, tmp_path / "s", executor="threads")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="n_workers=0"):
        run_sweep(spec, tmp_path / "s", n_workers=0)
    with pytest.raises(ValueError, match="scheduler"):
        run_sweep(spec, tmp_path / "s", executor="local", scheduler="tcp://x:1")


def test_an_unreadable_checkpoint_left_by_a_killed_run_is_discarded(tmp_path) -> None:
    spec = SweepSpec.from_dict({**TINY, "oscillatory": {**TINY["oscillatory"], "omega": 0.3}})
    (point,) = expand(spec)
    store = Store(tmp_path / "s")
    (store.root / "checkpoints").mkdir()
    (store.root / "checkpoints" / f"{point.key}.npz").write_bytes(b"not a zip file")
    result = run_sweep(spec, store, executor="local")
    assert [r["status"] for r in result.results] == ["complete"]
    assert not (store.root / "checkpoints" / f"{point.key}.npz").exists()


def test_a_task_broken_by_the_shutdown_leaves_its_point_missing_not_failed(tmp_path) -> None:
    """An in-process task that fails while its executor shuts down (Ctrl-C closed the client
    under it) writes no error.json: the point is missing and the next run computes it."""
    from foamshear.workflow.tasks import STOPPING, run_task

    tiny = {"cycles": 1, "transient_cycles": 0, "n_phase": 16}
    grid = [{"omega": 0.3, "dt": 5.0}]  # dt far above the limit: the task fails
    spec = SweepSpec.from_dict({"n_total": 80, "phi": 0.86, "oscillatory": tiny, "grid": grid})
    (point,) = [p for p in expand(spec) if p.protocol != "packing"]
    store = Store(tmp_path / "s")
    STOPPING.set()
    try:
        r = run_task(str(store.root), point.params())
    finally:
        STOPPING.clear()
    assert r == {"key": point.key, "status": "interrupted"}
    assert store.status(point.key) == "missing" and store.error(point.key) is None
    r = run_task(str(store.root), point.params())  # the same failure, not shutting down
    assert r["status"] == "failed" and store.status(point.key) == "failed"


def test_a_record_of_one_cycle_from_rest_keeps_its_phase_and_says_why_no_profile() -> None:
    """Its only peak instant is t = 0 (the packing at rest): Δ is measured, the profile is NaN
    with the reason, so that a sweep's table still holds the point."""
    from foamshear import make_packing, simulate_oscillatory
    from foamshear.workflow.tasks import analyse_run

    run = simulate_oscillatory(make_packing(n_total=80, seed=5), omega=0.4, cycles=1,
                               transient_cycles=0, n_phase=16)  # fmt: skip
    a = analyse_run(run.dataset)
    assert "error" not in a and np.isfinite(a["total_phase"]["Delta"])
    assert np.isnan(a["profile"]["profile"]).all() and "t = 0" in a["profile"]["error"]
    assert len(a["profile"]["y_over_Ly"]) == len(a["profile"]["profile"])
