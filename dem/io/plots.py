"""Figures people look at: load-deflection curves and side-face crack maps (PNG, matplotlib Agg)."""
from __future__ import annotations

import os
from typing import Sequence

import numpy as np

from stageio import atomic_path

__all__ = ["plot_load_deflection", "plot_crack_map"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_load_deflection(
    path: str | os.PathLike,
    curves: Sequence[tuple[str, np.ndarray, np.ndarray]],
    title: str = "",
    marks: Sequence[tuple[str, float, float]] = (),
) -> None:
    """Load (kN) against displacement (mm) for several named curves ``(label, disp_m, load_N)``.

    ``marks``: labelled points ``(label, disp_m, load_N)`` such as the peak or crack onset.
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    for label, d, p in curves:
        ax.plot(np.asarray(d) * 1e3, np.asarray(p) / 1e3, label=label, lw=1.4)
    for label, d, p in marks:
        ax.plot([d * 1e3], [p / 1e3], "o", ms=5)
        ax.annotate(label, (d * 1e3, p / 1e3), textcoords="offset points", xytext=(6, 4), fontsize=8)
    ax.set_xlabel("displacement [mm]")
    ax.set_ylabel("load [kN]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)


def plot_crack_map(
    path: str | os.PathLike,
    contact_x_m: np.ndarray,
    contact_z_m: np.ndarray,
    omega: np.ndarray,
    beam_length_m: float,
    depth_m: float,
    bearings_x_m: Sequence[float] = (),
    crack_x_m: float | None = None,
    title: str = "",
) -> None:
    """Side view (x along the beam from mid-span, z up) of every bond coloured by damage ω.

    Undamaged bonds are drawn faint; damaged ones on top, so cracks read like the seed's Fig. 9a.
    """
    plt = _plt()
    x = np.asarray(contact_x_m) * 1e3
    z = np.asarray(contact_z_m) * 1e3
    w = np.asarray(omega)
    order = np.argsort(w)
    fig, ax = plt.subplots(figsize=(8.0, 2.6), dpi=130)
    sc = ax.scatter(x[order], z[order], c=w[order], s=3, cmap="inferno_r", vmin=0, vmax=1, linewidths=0)
    for xb in bearings_x_m:
        ax.axvline(xb * 1e3, color="0.6", lw=0.6, ls=":")
    if crack_x_m is not None and np.isfinite(crack_x_m):
        ax.axvline(crack_x_m * 1e3, color="tab:blue", lw=0.8, ls="--", label="main crack")
        ax.legend(fontsize=7, loc="upper right")
    ax.set_xlim(-beam_length_m / 2 * 1e3, beam_length_m / 2 * 1e3)
    ax.set_aspect("equal")
    ax.set_xlabel("x from mid-span [mm]")
    ax.set_ylabel("z [mm]")
    fig.colorbar(sc, ax=ax, label="damage ω", fraction=0.025, pad=0.01)
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
