"""The γ̇ → 0 part of a reproduction: a preset's [quasistatic] table and what it computes."""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest

from foamshear.analysis import FlowCurve
from foamshear.paper.reproduce import (
    PresetError,
    Series,
    _quasistatic,
    _state_points,
    load_preset,
    preset_from_dict,
)
from foamshear.workflow.quasistatic import make_packing_task
from foamshear.workflow.spec import expand
from foamshear.workflow.store import Store


def test_the_full_preset_has_the_quasistatic_part_and_the_others_do_not():
    full = load_preset("full")
    assert (full.aqs_strain_step, full.aqs_max_strain) == (3e-4, 2.0)
    assert len(full.jamming_phis) >= 8
    assert any("quasistatic shear" in line for line in full.summary_lines())
    # every other φ of the series: the coarser step of the state-point table
    assert (full.state_aqs_strain_step, full.state_aqs_max_strain) == (1e-3, 1.5)
    assert any("every other phi" in line for line in full.summary_lines())
    for name in ("test", "quick"):
        assert load_preset(name).aqs_strain_step == 0.0
        assert load_preset(name).state_aqs_strain_step == 0.0


def test_a_bad_quasistatic_table_is_one_line():
    from importlib import resources

    raw = tomllib.loads(resources.files("foamshear.paper").joinpath("presets/test.toml")
                        .read_text())  # fmt: skip
    raw["quasistatic"] = {"strain_step": -1.0, "max_strain": 2.0}
    with pytest.raises(PresetError, match=r"quasistatic\.strain_step"):
        preset_from_dict(raw)
    raw["quasistatic"] = {"strain_step": 1e-3, "max_strain": 2.0, "jamming_phis": [1.5]}
    with pytest.raises(PresetError, match="jamming_phis"):
        preset_from_dict(raw)


def test_quasistatic_of_the_reference_point(tmp_path):
    preset = dataclasses.replace(load_preset("test"), aqs_strain_step=1e-2, aqs_max_strain=0.8,
                                 jamming_phis=(0.85, 0.86, 0.87, 0.88, 0.9))  # fmt: skip
    point = next(p for p in expand(preset.sweep_spec()) if p.protocol == "steady")
    rates = np.geomspace(1e-4, 1e-1, 8)
    ref = Series(phi=preset.phi_ref, damping=preset.damping_ref)
    ref.objects["flow"] = FlowCurve(n_high=3).compute_arrays(rates, 1e-3 + 0.05 * rates**0.5)
    q = _quasistatic(tmp_path, point, preset, ref, lambda line: None)
    assert q["status"] == "ok", q
    assert q["yield_stress"] > 0 and q["G0"] > 0
    assert q["gamma_y"] == pytest.approx(q["yield_stress"] / q["G0"])
    assert 0.8 < q["phi_J"] < 0.87
    assert q["crossover"]["yield_stress"] == q["yield_stress"]
    again = _quasistatic(tmp_path, point, preset, ref, lambda line: None)  # from the store
    assert again["yield_stress"] == q["yield_stress"]


def test_state_points_of_every_phi_of_the_series(tmp_path):
    preset = dataclasses.replace(load_preset("test"), aqs_strain_step=1e-2, aqs_max_strain=0.8,
                                 jamming_phis=(0.85, 0.86, 0.87, 0.88, 0.9),
                                 state_aqs_strain_step=1e-2, state_aqs_max_strain=0.8)  # fmt: skip
    points = expand(preset.sweep_spec())
    store = Store(str(tmp_path / "store"))
    for p in points:
        assert make_packing_task(str(tmp_path / "store"), p.packing.model_dump())["status"] != (
            "failed"
        )
    say = lambda line: None  # noqa: E731
    bare = _state_points(tmp_path, store, points, preset, None, say)  # the test preset's cost
    assert [r["phi"] for r in bare] == [0.86, 0.9]
    assert all(r["pressure"] > 0 and "G0" not in r and "sigma_y" not in r for r in bare)
    ref_point = next(p for p in points if p.packing.phi == preset.phi_ref)
    q = _quasistatic(tmp_path, ref_point, preset, Series(phi=0.86, damping=2.0), say)
    lo, hi = _state_points(tmp_path, store, points, preset, q, say)
    assert lo["sigma_y"] == q["yield_stress"] and lo["G0"] == q["G0"]
    # further from jamming: higher pressure, stiffer, stronger
    assert hi["pressure"] > lo["pressure"] > 0 and hi["G0"] > lo["G0"] > 0
    assert hi["sigma_y"] > lo["sigma_y"] > 0
    assert hi["phi_minus_phi_J"] - lo["phi_minus_phi_J"] == pytest.approx(0.04)
    assert hi["gamma0_over_gamma_y"] == pytest.approx(preset.amplitude / hi["Ly"] / hi["gamma_y"])
    assert hi["aqs_strain_step"] == 1e-2
