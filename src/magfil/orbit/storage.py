"""A continued branch on disk: NetCDF (h5netcdf), rewritten atomically after every point.

One file holds the points (parameter, ``D``, stability, leading multipliers, shape and
tangent, residual and the integration ``rtol`` each was corrected at), the bifurcations
found so far and, in its attributes, everything that defines the run (base parameters,
continued parameter, bounds, solver options, period multiple). A run
that stops - killed, out of time, failed - leaves a readable file; the same command resumes
from its last point (:func:`load_branch`).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from .._version import __version__
from ..errors import InputError
from .continuation import Bifurcation, BranchPoint


def branch_dataset(points, bifurcations, meta: dict, n_multipliers: int):
    """An :class:`xarray.Dataset` of ``points`` and ``bifurcations``; ``meta`` goes to attrs."""
    import xarray as xr

    k = n_multipliers
    mu = np.full((len(points), k), np.nan, dtype=complex)
    for i, p in enumerate(points):
        mu[i, : min(k, p.multipliers.size)] = p.multipliers[:k]
    n = points[0].u.size if points else 0
    bif_u = np.array([b.u for b in bifurcations]).reshape(len(bifurcations), n)
    # the critical eigenvector (real part, the direction branch switching takes); NaN if none
    bif_v = np.array(
        [np.full(n, np.nan) if b.eigenvector is None else np.real(b.eigenvector) for b in bifurcations]
    ).reshape(len(bifurcations), n)
    ds = xr.Dataset(
        {
            "parameter": ("point", np.array([p.parameter for p in points])),
            "D": ("point", np.array([p.observable for p in points])),
            "stable": ("point", np.array([p.stable for p in points], dtype=np.int8)),
            "multiplier_real": (("point", "multiplier"), mu.real),
            "multiplier_imag": (("point", "multiplier"), mu.imag),
            "spectral_radius": ("point", np.nanmax(np.abs(mu), axis=1) if points else np.zeros(0)),
            "theta": (("point", "link"), np.array([p.u for p in points]).reshape(len(points), n)),
            "tangent": (
                ("point", "unknown"),
                np.array([p.tangent for p in points]).reshape(len(points), n + 1),
            ),
            "iterations": ("point", np.array([p.iterations for p in points], dtype=np.int32)),
            "step": ("point", np.array([p.step for p in points])),
            "residual": ("point", np.array([p.residual for p in points])),
            "rtol": ("point", np.array([p.rtol for p in points])),
            "bifurcation_kind": ("bifurcation", np.array([b.kind for b in bifurcations], dtype=object)),
            "bifurcation_parameter": ("bifurcation", np.array([b.parameter for b in bifurcations])),
            "bifurcation_D": ("bifurcation", np.array([b.observable for b in bifurcations])),
            "bifurcation_multiplier_real": (
                "bifurcation",
                np.array([b.multiplier.real for b in bifurcations]),
            ),
            "bifurcation_multiplier_imag": (
                "bifurcation",
                np.array([b.multiplier.imag for b in bifurcations]),
            ),
            "bifurcation_index": ("bifurcation", np.array([b.index for b in bifurcations], dtype=np.int32)),
            "bifurcation_theta": (("bifurcation", "link"), bif_u),
            "bifurcation_eigenvector": (("bifurcation", "link"), bif_v),
            "bifurcation_meets": ("bifurcation", np.array([b.meets for b in bifurcations], dtype=object)),
            "bifurcation_criticality": (
                "bifurcation",
                np.array([b.criticality for b in bifurcations], dtype=object),
            ),
            "bifurcation_c2": ("bifurcation", np.array([b.c2 for b in bifurcations], dtype=float)),
            "bifurcation_c2_error": (
                "bifurcation",
                np.array([b.c2_error for b in bifurcations], dtype=float),
            ),
            "bifurcation_amplitude_coefficient": (
                "bifurcation",
                np.array([b.amplitude_coefficient for b in bifurcations], dtype=float),
            ),
            "bifurcation_c2_spacing_change": (
                "bifurcation",
                np.array([b.c2_spacing_change for b in bifurcations], dtype=float),
            ),
            "bifurcation_c2_precise": (
                "bifurcation",
                np.array([b.c2_precise for b in bifurcations], dtype=np.int8),
            ),
        },
        coords={"point": np.arange(len(points)), "link": np.arange(1, n + 1)},
    )
    ds.attrs.update({key: json.dumps(value) for key, value in meta.items()})
    ds.attrs["magfil_version"] = __version__
    return ds


def save_branch(path, points, bifurcations, meta: dict, n_multipliers: int) -> Path:
    """Write the branch to ``path`` through a temporary file and an atomic rename."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    branch_dataset(points, bifurcations, meta, n_multipliers).to_netcdf(tmp, engine="h5netcdf")
    with open(tmp, "rb") as handle:
        os.fsync(handle.fileno())
    os.replace(tmp, path)
    return path


def require_same_run(path, stored: dict, meta: dict) -> None:
    """InputError unless the branch file ``path`` (its attributes ``stored``) was written for ``meta``."""
    want = json.loads(json.dumps(meta))
    differ = sorted(key for key in set(want) | set(stored) if want.get(key) != stored.get(key))
    if differ:
        raise InputError(
            f"{path} holds a different continuation (differs in {', '.join(differ)}); "
            "remove it or choose another --out."
        )


def is_branch_file(path) -> bool:
    """Whether ``path`` is a readable NetCDF file of :func:`save_branch` (``False`` for any
    other file, or none)."""
    import xarray as xr

    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            return "parameter" in ds.attrs and "bifurcation_kind" in ds.variables and "theta" in ds.variables
    except (OSError, ValueError):
        return False


def load_branch(path, meta: dict | None = None):
    """``(points, bifurcations, meta)`` from a file of :func:`save_branch`.

    With ``meta``, the file must have been written for the same run (else InputError).
    """
    import xarray as xr

    with xr.open_dataset(path, engine="h5netcdf") as ds:
        ds = ds.load()
    stored = {key: json.loads(ds.attrs[key]) for key in ds.attrs if key != "magfil_version"}
    if meta is not None:
        require_same_run(path, stored, meta)
    mu = ds["multiplier_real"].values + 1j * ds["multiplier_imag"].values
    points = [
        BranchPoint(
            parameter=float(ds["parameter"][i]),
            u=ds["theta"].values[i],
            tangent=ds["tangent"].values[i],
            multipliers=mu[i][np.isfinite(mu[i])],
            observable=float(ds["D"][i]),
            iterations=int(ds["iterations"][i]),
            step=float(ds["step"][i]),
            residual=float(ds["residual"][i]) if "residual" in ds else float("nan"),
            rtol=float(ds["rtol"][i]) if "rtol" in ds else float("nan"),
        )
        for i in range(ds.sizes["point"])
    ]
    bifurcations = [
        Bifurcation(
            kind=str(ds["bifurcation_kind"].values[j]),
            parameter=float(ds["bifurcation_parameter"][j]),
            u=ds["bifurcation_theta"].values[j],
            observable=float(ds["bifurcation_D"][j]),
            multiplier=complex(ds["bifurcation_multiplier_real"][j], ds["bifurcation_multiplier_imag"][j]),
            index=int(ds["bifurcation_index"][j]),
            eigenvector=_eigenvector(ds, j),
            meets=str(ds["bifurcation_meets"].values[j]) if "bifurcation_meets" in ds else "",
            **_criticality(ds, j),
        )
        for j in range(ds.sizes.get("bifurcation", 0))
    ]
    return points, bifurcations, stored


def _criticality(ds, j: int) -> dict:
    """The stored classification of pitchfork ``j`` (none in a file from before it was stored)."""
    if "bifurcation_criticality" not in ds:
        return {}
    return {
        "criticality": str(ds["bifurcation_criticality"].values[j]),
        "c2": float(ds["bifurcation_c2"][j]),
        "c2_error": float(ds["bifurcation_c2_error"][j]),
        "amplitude_coefficient": float(ds["bifurcation_amplitude_coefficient"][j]),
        **(
            {"c2_spacing_change": float(ds["bifurcation_c2_spacing_change"][j])}
            if "bifurcation_c2_spacing_change" in ds
            else {}
        ),
        **({"c2_precise": bool(ds["bifurcation_c2_precise"][j])} if "bifurcation_c2_precise" in ds else {}),
    }


def _eigenvector(ds, j: int) -> np.ndarray | None:
    """The stored critical eigenvector of bifurcation ``j``; None where there is none (or the
    file is from before it was stored)."""
    if "bifurcation_eigenvector" not in ds:
        return None
    v = ds["bifurcation_eigenvector"].values[j]
    return v.copy() if np.isfinite(v).all() else None
