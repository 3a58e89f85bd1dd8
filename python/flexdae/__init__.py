"""flexdae from Python: model-based feedforward for elastic robot manipulators.

A :class:`Robot` is a spec (YAML) with the generated model of its structure
(``make generate ROBOT=spec.yaml`` writes it). Its methods run the same code as
the ``flexdae`` command line, take and return numpy arrays, and raise
:class:`FlexdaeError` with the command line's messages.
"""

import json
from typing import NamedTuple

import numpy as np

from ._native import FlexdaeError
from ._native import Robot as _NativeRobot
from ._native import import_urdf as _import_urdf

__all__ = ["FlexdaeError", "ImportedSpec", "Robot", "import_urdf"]


class ImportedSpec(NamedTuple):
    """A spec made by :func:`import_urdf`: its YAML ``text`` and the import's
    ``notes`` (links welded into others, frames turned onto their axis)."""

    text: str
    notes: list[str]


def import_urdf(urdf, elasticity, out=None):
    """A robot spec from the URDF file ``urdf`` and the elasticity overlay
    file ``elasticity`` (``flexdae import-urdf``), also written to ``out`` if
    given; ``make generate ROBOT=out`` then makes its model."""
    imported = ImportedSpec(*_import_urdf(str(urdf), str(elasticity)))
    if out is not None:
        with open(out, "w", encoding="utf-8") as f:
            f.write(imported.text)
    return imported


def _array(values):
    """``values`` as float64 in C order and aligned, what the extension reads
    (lists too; arrays that pickling or slicing left strided or unaligned are copied)."""
    return np.require(values, dtype=np.float64, requirements=["C", "A"])


class Robot(_NativeRobot):
    """A robot spec and its generated model; ``parameters`` (a dict of
    name to value) replace the spec's values."""

    def eval(self, q_a, q_m, v_a, v_m, a_a):
        """The model's terms at one state: ``mass_matrix``, ``arm_residual``,
        ``rhs_a``, ``tau_m``, ``motor_inertia``, ``tool_position``,
        ``tool_rotation``, ``z``, ``dz_dq_a``."""
        return super().eval(*(_array(v) for v in (q_a, q_m, v_a, v_m, a_a)))

    def ffw(self, z, h, order=None, guess=None, noncausal=False, pre_actuation=None, post_actuation=None,
            preview=False, preview_time=None, allow_rough=False, reference_origin=None):
        """The feedforward of the reference ``z`` (a row per sample ``t_k = k h``)
        from rest at its first row: ``t``, ``u``, ``q_a``, ``q_m``, ``v_a``,
        ``v_m``. Causal (BDF ``order``, default 1); with ``noncausal`` the
        stable inversion over the whole path (rows from ``-T_pre``); with
        ``preview`` the controller's preview solver, stepped as a controller
        steps it (look-ahead ``preview_time`` in seconds, default from the
        unstable zeros; rows from ``-P h``), with ``unbalanced_deflection``: per
        row and output the tool's static deflection under the elastic forces
        the step leaves unbalanced, its own check (the closed-loop path error
        was 0.6 to 0.9 times its largest on spatial3r's 20 mm move; NaN where
        the arm's stiffness at rest is singular). Those two default to BDF 4 (3 below h = 0.24 ms),
        or 2 where that would make a decaying internal mode grow or miss an
        unstable zero. A reference that
        jumps or kinks (its fourth difference far above the rest of the path)
        is refused with the rows named, unless ``allow_rough``. With
        ``reference_origin`` (one value per output) the rows of ``z`` are
        offsets from it: offsets from the path's centre round as the path
        does, not as the tool's distance from the base, which at small sample
        times shows in the torque as chatter."""
        origin = None if reference_origin is None else [float(v) for v in reference_origin]
        return super().ffw(_array(z), h, order, guess, noncausal, pre_actuation, post_actuation, preview, preview_time,
                           allow_rough, origin)

    def simulate(self, u, h, z0, guess=None):
        """The robot from rest at the output ``z0``, each row of ``u`` held for
        ``h``: ``t``, ``q_a``, ``q_m``, ``v_a``, ``v_m``, ``z`` at the samples."""
        return super().simulate(_array(u), h, list(z0), guess)

    def identify(self, u, q_m, h, names, order=4):
        """Estimates (``parameters``) and standard deviations (``std``) of the
        parameters ``names`` from motor torques ``u`` and positions ``q_m`` (a
        row per sample, at rest at the first), with ``iterations`` and
        ``condition``."""
        return super().identify(_array(u), _array(q_m), h, list(names), order)

    def analyze(self, configuration):
        """The model linearised at rest with the actuated DOFs at
        ``configuration``: modes with the motors free and locked, the
        transmission zeros of ``u -> Z``, the minimum-phase verdict and the
        decoupling matrix's rank and singular values (``flexdae analyze``)."""
        return json.loads(self.analyze_json(list(configuration)))
