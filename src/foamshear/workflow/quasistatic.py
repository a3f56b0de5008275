"""Athermal quasistatic shear as a workflow task: plain parameters in, a record in the store out.

`run_quasistatic_task` has the signature of `foamshear.workflow.sweep.run_point_task`
(``store_root``, ``params``, ``after``) so that it can be registered as a task kind of the
executor: it reads the point's packing from the store (made by
`make_packing_task`, same packing key as a sweep's), runs
`foamshear.simulate_quasistatic` with a checkpoint in ``STORE/checkpoints/<key>.npz`` (a killed
task resumes bit-identically), analyses it with `foamshear.analysis.yielding.QuasistaticCurve`
and writes ``run.nc``, ``params.json``, ``analysis.json`` and ``provenance.json`` atomically.

The parameters of a point (`quasistatic_params`)::

    {"protocol": "quasistatic",
     "packing": {n_total, phi, size_ratio, aspect, seed},        # PackingParams
     "run": {strain_step, max_strain, ftol, ...}}                 # QuasistaticParams

and its record key is `foamshear.workflow.store.state_key` of them.
"""

from __future__ import annotations

import time
from typing import Any

from foamshear.model.params import PackingParams, QuasistaticParams, validate
from foamshear.workflow.store import Store, packing_key, state_key, write_json
from foamshear.workflow.tasks import environment as _environment
from foamshear.workflow.tasks import error_info as _error_info
from foamshear.workflow.tasks import now as _now

__all__ = ["quasistatic_key", "quasistatic_params", "run_quasistatic_task"]


def quasistatic_params(
    packing: dict[str, Any] | None = None, run: dict[str, Any] | None = None
) -> dict[str, Any]:
    """The validated, defaults-filled parameters of one quasistatic point (plain JSON data).

    Raises `foamshear.model.params.ParameterError` (one line) for a value out of range.
    """
    pk = validate(PackingParams, dict(packing or {}), "packing")
    rn = validate(QuasistaticParams, dict(run or {}), "quasistatic")
    return {"protocol": "quasistatic", "packing": pk.model_dump(), "run": rn.model_dump()}


def quasistatic_key(params: dict[str, Any]) -> str:
    """Record key of a point: `state_key` of its validated parameters."""
    p = quasistatic_params(params.get("packing"), params.get("run"))
    return state_key(p)


def run_quasistatic_task(
    store_root: str, params: dict[str, Any], after: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Run one quasistatic point and write its record; skipped if already complete.

    Parameters
    ----------
    store_root : str
        The store (a shared file system for remote workers).
    params : dict
        `quasistatic_params` of the point.
    after : dict, optional
        The result of the packing task (only orders the tasks).

    Returns
    -------
    dict
        ``key``, ``status`` ("complete", "skipped" or "failed"), ``error`` (one line) for a
        failure, and ``wall_time_s``, ``task_time_s``, ``yield_stress`` for a completed point.
    """
    from foamshear.analysis.yielding import QuasistaticCurve
    from foamshear.engine.quasistatic import simulate_quasistatic
    from foamshear.model.packing import Packing

    del after
    params = quasistatic_params(params.get("packing"), params.get("run"))
    key, pkey = state_key(params), packing_key(params["packing"])
    store = Store(store_root, create=False)
    if store.status(key) == "complete":
        return {"key": key, "status": "skipped"}
    started = _now()
    t0 = time.perf_counter()
    checkpoint = store.checkpoint_path(key)
    try:
        pstatus = store.status(pkey, "packings")
        if pstatus != "complete":
            perr = store.error(pkey, "packings") or {}
            why = perr.get("error", f"its record is {pstatus}")
            raise RuntimeError(f"the packing (record {pkey}) could not be made: {why}")
        packing = Packing.load(store.packing_dir(pkey) / "packing.gsd")
        checkpoint.parent.mkdir(exist_ok=True)
        try:  # resumes from the checkpoint a killed attempt left (bit-identical)
            run = simulate_quasistatic(packing, checkpoint=checkpoint, **params["run"])
        except ValueError as exc:
            if not (checkpoint.is_file() and "checkpoint" in str(exc)):
                raise
            checkpoint.unlink()
            run = simulate_quasistatic(packing, checkpoint=checkpoint, **params["run"])
        try:
            analysis: dict[str, Any] = QuasistaticCurve().compute(run.dataset).to_dict()
        except ValueError as exc:  # too short for a steady state: the run stays valid
            analysis = {"error": f"{type(exc).__name__}: {exc}"}
        attrs = run.dataset.attrs
        wall = float(attrs["wall_time_s"])
        with store.transaction("records", key) as tmp:
            run.save(tmp)
            write_json(tmp / "params.json", {**params, "key": key, "packing_key": pkey})
            write_json(tmp / "analysis.json", analysis)
            write_json(
                tmp / "provenance.json",
                {
                    "started": started,
                    "finished": _now(),
                    "wall_time_s": wall,
                    "task_time_s": time.perf_counter() - t0,
                    "fire_steps": int(attrs["fire_steps_total"]),
                    "seed": params["packing"]["seed"],
                    "n_interior": int(attrs["n_interior"]),
                    **_environment(),
                },
            )
        checkpoint.unlink(missing_ok=True)
    except Exception as exc:
        info = _error_info(exc, started)
        store.write_error(key, {**params, "key": key, "packing_key": pkey}, info)
        return {"key": key, "status": "failed", "error": info["error"]}
    return {
        "key": key,
        "status": "complete",
        "wall_time_s": wall,
        "task_time_s": time.perf_counter() - t0,
        "yield_stress": analysis.get("yield_stress"),
    }


def make_packing_task(store_root: str, packing_params: dict[str, Any]) -> dict[str, Any]:
    """Make (or find) the packing record of ``packing_params`` in the store, as a sweep does.

    The record is the workflow's packing task (`foamshear.workflow.tasks.run_task`), with the
    same key as a sweep's packing, so an AQS run and the sweep's runs share it.
    """
    from foamshear.model.params import PackingParams, validate
    from foamshear.workflow.tasks import StatePoint, run_task

    point = StatePoint("packing", validate(PackingParams, dict(packing_params), "packing"))
    return run_task(store_root, point.params())
