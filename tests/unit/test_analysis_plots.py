"""Every analysis object's ``plot(ax=None)`` returns labelled Axes (negative Δ stay visible)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.axes import Axes

from foamshear.analysis import (
    FlowCurve,
    LocalPhase,
    Moduli,
    PhaseCrossover,
    ProfileShape,
    TotalPhase,
    VelocityProfile,
    herschel_bulkley,
)
from foamshear.theory import KelvinVoigt


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _objects() -> list[object]:
    kv = KelvinVoigt(G=1e-3, eta=0.5, Ly=10.0, A=0.8)
    ds = kv.as_run(0.02, n_bins=8, cycles=3, n_phase=32)
    omega = np.geomspace(kv.omega_p / 30, 30 * kv.omega_p, 16)
    delta = kv.total_phase(omega)
    delta[1] = -delta[1]  # a negative Δ
    rates = np.geomspace(1e-5, 10, 14)
    profiles = [VelocityProfile().compute(kv.as_run(w, n_bins=8, cycles=2, n_phase=16))
                for w in (0.01, 0.03, 0.1, 0.3)]  # fmt: skip
    return [
        LocalPhase().compute(ds),
        TotalPhase().compute(ds),
        profiles[0],
        ProfileShape().compute(profiles),
        PhaseCrossover(m=1.0).compute(omega, delta),
        FlowCurve().compute_arrays(rates, herschel_bulkley(rates, 1e-3, 0.1, 0.5)),
        Moduli().compute(ds),
    ]


def test_plots_return_labelled_axes() -> None:
    for obj in _objects():
        ax = obj.plot()  # type: ignore[attr-defined]
        assert isinstance(ax, Axes)
        assert ax.get_xlabel() and ax.get_ylabel()
        _, given = plt.subplots()
        assert obj.plot(ax=given) is given  # type: ignore[attr-defined]


def test_phase_crossover_plot_shows_negative_values_on_a_symlog_axis() -> None:
    pc = _objects()[4]
    ax = pc.plot()  # type: ignore[attr-defined]
    assert ax.get_yscale() == "symlog"
    assert ax.get_ylim()[0] < 0


def test_save_figure_keeps_dots_in_the_stem(tmp_path):
    import matplotlib.pyplot as plt

    from foamshear.plotting.analysis import save_figure

    fig, _ax = plt.subplots()
    paths = save_figure(fig, tmp_path / "profiles_0.03")
    assert [p.name for p in paths] == ["profiles_0.03.pdf", "profiles_0.03.png"]
    assert all(p.is_file() for p in paths)


def test_a_modulus_error_reaching_zero_is_drawn_upwards_only() -> None:
    """One ω with G'' ± a larger error: on log axes the lower bar would run to the bottom."""
    from foamshear.plotting.analysis import plot_moduli

    ax = plot_moduli([0.01], [2e-3], [1e-4], [1e-4], [5e-4])
    bars = [c for c in ax.collections if len(c.get_segments())]
    lows = [min(seg[:, 1].min() for seg in c.get_segments()) for c in bars]
    assert len(bars) == 2 and min(lows) > 0  # G' from 1.9e-3, G'' from its value 1e-4 up
    assert max(seg[:, 1].max() for seg in bars[1].get_segments()) == pytest.approx(6e-4)
    assert "G'': error ≥ value at 1 ω" in ax.get_legend().get_title().get_text()
    plt.close(ax.figure)


def test_log_axes_of_less_than_a_decade_have_short_labels() -> None:
    """0.03 … 0.1: the labels between the decades are plain numbers, not 3×10⁻² (which ran into
    each other)."""
    from foamshear.plotting.analysis import plot_moduli, short_log_labels

    ax = plot_moduli([0.03, 0.1], [0.1, 0.4], [0.12, 0.45])
    short_log_labels(ax)
    ax.figure.canvas.draw()
    labels = [t.get_text() for t in ax.xaxis.get_minorticklabels() if t.get_text()]
    assert "$\\mathdefault{0.03}$" in labels and "$\\mathdefault{0.04}$" in labels, labels
    assert not any("times" in t for t in labels), labels
    plt.close(ax.figure)


def test_a_phase_error_reaching_zero_on_a_log_axis_is_drawn_upwards_only() -> None:
    from foamshear.plotting.analysis import plot_total_phase

    ax = plot_total_phase([0.01, 0.03], [0.1, 0.2], [0.3, 0.05])
    low = min(seg[:, 1].min() for c in ax.collections for seg in c.get_segments())
    assert ax.get_yscale() == "log" and low == pytest.approx(0.1)  # the first bar starts at Δ
    assert "error ≥ Δ at 1 ω" in ax.get_legend().get_title().get_text()
    plt.close(ax.figure)
    neg = plot_total_phase([0.01, 0.03], [-0.1, 0.2], [0.3, 0.05])  # symlog: bars as they are
    assert neg.get_yscale() == "symlog"
    assert min(seg[:, 1].min() for c in neg.collections for seg in c.get_segments()) < -0.3
    plt.close(neg.figure)
