"""Prediction of a test record: the specimen and test its record.yaml describes, simulated with
material parameters from its material block, over packing seeds.

Material: a calibration on virtual material tests (``calibration`` stage file: its CPM parameters
and targets) carried to the record's stated values by the scaling laws of
:func:`dem.calibration.material.scale_params` (``ratio="keep"``: E and ft,split exact, fc follows
ft,split at the calibration's fc/ft,split).  ft,split: the record's ``ft_split_MPa``, else its
``ft_MPa`` (fib MC2010 eq. 5.1-4, α_sp = 1), else fib MC2010's fctm from ``fc_MPa`` (eq. 5.1-3).
The CPM's own fracture energy is not a material input: the softening (``rel_ductility``) is
calibrated (:mod:`dem.calibration.fracture`) to the record's ``GF_N_per_m``, else fib MC2010's
73·fcm^0.18 (eq. 5.1-9), by the virtual work-of-fracture test, or, with ``calibrate_on``, to the
work under those records' own curves.  The sphere size is the material's
(:func:`dem.calibration.fracture.particle_diameter_mm` of ``max_aggregate_mm``), the same for
every specimen.

The simulation is displacement-driven (the rollers' crosshead at the auto rate of
:func:`dem.experiments.flexure.auto_rate_mm_per_s`), whatever channel the lab's closed loop
followed; the deflection is the net mid-span deflection (yoke at mid-depth, relative to the
supports).  No self weight (gravity off): the work of fracture has m·g·δ0 = 0.

SI inside; the result dict is in the record's units (N, mm, MPa, N/m).
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from dem.calibration import fracture
from dem.calibration.material import CalibrationError, Targets, scale_params
from dem.experiments import analysis
from dem.lab.records import Record
from dem.model import concrete
from dem.model.cpm import CpmParams

__all__ = ["PredictError", "material_targets", "material_params", "record_beam", "simulate_record",
           "calibrate_for", "predict"]


class PredictError(ValueError):
    """A record that cannot be predicted as it stands (names the file and field)."""


def material_targets(rec: Record, base: Targets) -> tuple[Targets, dict]:
    """Targets (SI) from a record's material block; ``base`` gives what the record leaves out (ν;
    fc from ft,split at the base ratio).  Returns (targets, where each value came from)."""
    m = rec.material
    src = {}
    if m.ft_split_MPa is not None:
        ft, src["ft_split"] = m.ft_split_MPa, "record ft_split_MPa"
    elif m.ft_MPa is not None:
        ft, src["ft_split"] = concrete.splitting_from_fct_MPa(m.ft_MPa), "record ft_MPa (fib MC2010 5.1-4, alpha_sp 1)"
    elif m.fc_MPa is not None:
        ft = concrete.splitting_from_fct_MPa(concrete.fctm_MPa(m.fc_MPa))
        src["ft_split"] = "fib MC2010 fctm(fc) (eq. 5.1-3)"
    else:
        raise PredictError(f"{rec.path}/record.yaml: field 'material': needs ft_split_MPa, ft_MPa or fc_MPa "
                           "(the tensile strength sets the beam's peak)")
    fc = m.fc_MPa if m.fc_MPa is not None else ft * 1e6 * base.fc / base.ft_split / 1e6
    src["fc"] = "record fc_MPa" if m.fc_MPa is not None else "from ft_split at the calibration's ratio"
    src["E"] = "record E_GPa"
    src["nu"] = "calibration's"
    return Targets(E=m.E_GPa * 1e9, nu=base.nu, fc=fc * 1e6, ft_split=ft * 1e6), src


def material_params(rec: Record, cal: dict) -> tuple[CpmParams, dict]:
    """CPM parameters for the record's concrete from a read calibration (``read_calibration``).
    Returns (params, info with the targets and the fc the model reaches)."""
    base = _achieved(cal)
    t, src = material_targets(rec, base)
    p = scale_params(cal["params"], base, t, cal.get("slopes"), ratio="keep")
    if rec.material.density_kg_m3 is not None:
        p = replace(p, density=rec.material.density_kg_m3)
    fc_model = t.ft_split * base.fc / base.ft_split
    info = dict(targets={k: v for k, v in t.as_dict().items()}, sources=src,
                fc_model_MPa=fc_model / 1e6, fc_target_MPa=t.fc / 1e6)
    return p, info


def _achieved(cal: dict) -> Targets:
    """What the calibrated parameters reach (its verification runs), else its targets."""
    a = cal.get("achieved") or {}
    try:
        return Targets(E=float(a["E"]), nu=float(a["nu"]), fc=float(a["fc"]), ft_split=float(a["ft_split"]))
    except (KeyError, TypeError, ValueError, CalibrationError):
        return cal["targets"]


def particle_mm(rec: Record, override_mm: float | None = None) -> float:
    if override_mm is not None:
        return float(override_mm)
    if rec.material.max_aggregate_mm is None:
        raise PredictError(f"{rec.path}/record.yaml: field 'material.max_aggregate_mm': missing; the sphere size is "
                           "tied to it (or give the sphere diameter, --particle-mm)")
    return fracture.particle_diameter_mm(rec.material.max_aggregate_mm)


def record_beam(rec: Record) -> fracture.NotchedBeam:
    sp, st = rec.specimen, rec.setup
    return fracture.NotchedBeam(length_mm=sp.length_mm, width_mm=sp.width_mm, depth_mm=sp.depth_mm,
                                span_mm=st.span_mm, notch_depth_mm=st.notch_depth_mm or 0.0,
                                notch_width_mm=st.notch_width_mm or 0.0, load_span_mm=st.load_span_mm)


#: how far a record without a load-deflection curve is loaded, mm of net mid-span deflection
DEFAULT_END_DEFLECTION_MM = 0.3


def end_deflection_mm(rec: Record) -> float:
    """How far to load: the record's last deflection, else :data:`DEFAULT_END_DEFLECTION_MM`."""
    if rec.curve is not None and rec.curve.deflection_mm is not None:
        return float(np.max(rec.curve.deflection_mm))
    return DEFAULT_END_DEFLECTION_MM


def simulate_record(rec: Record, params: CpmParams, d_mm: float, seeds=(1,), end_mm: float | None = None,
                    threads=None, log=None) -> list:
    """Runs of the record's specimen, one per packing seed (FlexureResults)."""
    beam = record_beam(rec)
    end = end_deflection_mm(rec) if end_mm is None else end_mm
    out = []
    for s in seeds:
        t0 = time.perf_counter()
        pk = fracture.pack_beam(beam, d_mm, seed=int(s))
        res = fracture.run_beam(params, beam, d_mm, end, packing=pk, threads=threads)
        if log:
            log(f"{rec.id} seed {s}: {pk.n} spheres, peak {res.peak_load_N:.1f} N, {res.steps} steps, "
                f"{time.perf_counter() - t0:.1f} s")
        out.append(res)
    return out


def _mean_curve(runs, end_m: float, n: int = 200):
    grid = np.linspace(0.0, end_m, n + 1)
    loads = []
    for r in runs:
        d, P = r.curve["deflection_m"], r.curve["load_N"]
        # the curve as a function of deflection: the running maximum of the deflection orders it
        dm = np.maximum.accumulate(d)
        loads.append(np.interp(grid, dm, P, right=np.nan))
    return grid, np.nanmean(np.array(loads), axis=0)


def calibrate_for(rec: Record, params: CpmParams, d_mm: float, calibrate_on=(), seed: int = 1, threads=None,
                  tol: float = 0.05, log=None):
    """The softening for ``rec``: on the ``calibrate_on`` records' curves (their work to their last
    deflection, summed), else on the work-of-fracture G_F target.  Returns (params, info)."""
    if calibrate_on:
        works, packs = [], []
        for c in calibrate_on:
            if c.curve is None or c.curve.deflection_mm is None:
                raise PredictError(f"{c.path}/curve.csv: column 'deflection_mm': --calibrate-on needs a "
                                   "load-deflection curve")
            end = float(np.max(c.curve.deflection_mm))
            works.append(fracture.record_work(c.curve.deflection_mm, c.curve.load_N, end))
            packs.append(fracture.pack_beam(record_beam(c), d_mm, seed=seed))
        target = float(sum(works))

        def measure(p):
            tot = 0.0
            for c, pk in zip(calibrate_on, packs):
                end = float(np.max(c.curve.deflection_mm))
                r = fracture.run_beam(p, record_beam(c), d_mm, end, packing=pk, threads=threads)
                dm = np.maximum.accumulate(r.curve["deflection_m"])
                tot += fracture.record_work(dm * 1e3, r.curve["load_N"], end)
            return tot

        res = fracture.calibrate_softening(measure, params, target, tol=tol, what="work to the curves' end [J]",
                                           log=log)
        info = dict(on=[c.id for c in calibrate_on], target_work_J=target)
    else:
        gf = rec.material.GF_N_per_m
        src = "record GF_N_per_m"
        if gf is None:
            if rec.material.fc_MPa is None:
                raise PredictError(f"{rec.path}/record.yaml: field 'material': needs GF_N_per_m or fc_MPa "
                                   "(fib MC2010 G_F = 73 fcm^0.18) for the softening")
            gf, src = fracture.mc2010_GF_N_per_m(rec.material.fc_MPa), "fib MC2010 73 fcm^0.18 (eq. 5.1-9)"
        pk = fracture.pack_beam(fracture.wof_beam(d_mm), d_mm, seed=seed)

        def measure(p):
            return fracture.virtual_work_of_fracture(p, d_mm, packing=pk, threads=threads)[0].GF_N_per_m

        res = fracture.calibrate_softening(measure, params, gf, tol=tol, log=log)
        info = dict(target_GF_N_per_m=gf, source=src, wof_beam_mm=fracture.wof_beam(d_mm).__dict__)
    info.update(res.to_dict())
    return res.params, info


def predict(rec: Record, cal: dict, calibrate_on=(), seeds=(1, 2, 3), threads=None, particle_override_mm=None,
            calibrate: bool = True, log=None) -> dict:
    """Predict ``rec`` (see the module doc).  Returns the JSON-ready result dict."""
    t0 = time.perf_counter()
    d_mm = particle_mm(rec, particle_override_mm)
    params, mat_info = material_params(rec, cal)
    soft = None
    if calibrate:
        params, soft = calibrate_for(rec, params, d_mm, calibrate_on, threads=threads, log=log)
    end_mm = end_deflection_mm(rec)
    runs = simulate_record(rec, params, d_mm, seeds, end_mm, threads=threads, log=log)
    beam = record_beam(rec)
    peaks = np.array([r.peak_load_N for r in runs])
    grid, mean = _mean_curve(runs, end_mm * 1e-3)
    ok = np.isfinite(mean)
    wof = analysis.work_of_fracture(grid[ok], mean[ok], beam.ligament_area_m2)
    nominal = analysis.flexural_strength(float(peaks.mean()), beam.span_mm * 1e-3, beam.width_mm * 1e-3,
                                         beam.depth_mm * 1e-3, beam.load_span_mm * 1e-3).strength_Pa / 1e6
    out = dict(
        record=rec.id, peak_load_N=float(peaks.mean()),
        peak_load_sd_N=float(peaks.std(ddof=1)) if peaks.size > 1 else 0.0,
        peak_loads_N=peaks.tolist(),
        deflection_at_peak_mm=float(np.mean([r.deflection_at_peak_m for r in runs]) * 1e3),
        nominal_strength_MPa=nominal,
        nominal_strength_formula="1.5 P S / (b D^2)" if beam.load_span_mm == 0 else "ASTM C78",
        load_at_0p1mm_N=float(analysis.load_at(grid[ok], mean[ok], 1e-4)),
        work_J=wof.work_J, work_of_fracture_N_per_m=wof.GF_N_per_m, end_load_fraction=wof.end_load_fraction,
        curve=[[float(a * 1e3), float(b)] for a, b in zip(grid[ok], mean[ok])],
        valid=[bool(r.validity.valid) for r in runs], failure_mode=[r.validity.mode for r in runs],
        seeds=list(seeds), particle_diameter_mm=d_mm, n_spheres=[r.n_spheres for r in runs],
        steps=[r.steps for r in runs], run_wall_s=[r.wall_s for r in runs],
        material=mat_info, softening=soft, rel_ductility=params.rel_ductility,
        cpm_params=params.as_dict(),
    )
    if rec.curve is not None:
        c = rec.curve
        pk = float(np.max(c.load_N))
        out["record_peak_load_N"] = pk
        out["peak_error_percent"] = 100.0 * (out["peak_load_N"] / pk - 1.0)
        if c.deflection_mm is not None:
            d = c.deflection_mm * 1e-3
            sim = np.interp(d, grid[ok], mean[ok], right=np.nan)
            m = np.isfinite(sim)
            out["rmse_N"] = float(np.sqrt(np.mean((sim[m] - c.load_N[m]) ** 2)))
            out["record_curve"] = [[float(a), float(b)] for a, b in zip(c.deflection_mm, c.load_N)]
            out["record_load_at_0p1mm_N"] = float(analysis.load_at(d, c.load_N, 1e-4))
            out["record_work_J"] = fracture.record_work(c.deflection_mm, c.load_N, end_mm)
            out["work_error_percent"] = 100.0 * (out["work_J"] / out["record_work_J"] - 1.0)
            out["load_at_0p1mm_error_percent"] = 100.0 * (out["load_at_0p1mm_N"] / out["record_load_at_0p1mm_N"] - 1.0)
    out["wall_s"] = time.perf_counter() - t0
    return out
