import os
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]

class FlexdaeError(ValueError):
    """A refusal or failure of flexdae, with the command line's message."""

class Robot:
    def __init__(self, spec: str, parameters: dict[str, float] | None = None) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def dofs(self) -> list[str]: ...
    @property
    def motors(self) -> list[str]: ...
    @property
    def outputs(self) -> list[str]: ...
    @property
    def parameters(self) -> dict[str, float]: ...
    def eval(self, q_a: Array, q_m: Array, v_a: Array, v_m: Array, a_a: Array) -> dict[str, Array]:
        """mass_matrix, arm_residual, rhs_a, tau_m, motor_inertia, tool_position, tool_rotation, z, dz_dq_a."""
    def ffw(
        self,
        z: Array,
        h: float,
        order: int | None = None,
        guess: Sequence[float] | None = None,
        noncausal: bool = False,
        pre_actuation: float | None = None,
        post_actuation: float | None = None,
        preview: bool = False,
        preview_time: float | None = None,
    ) -> dict[str, Array]:
        """t, u, q_a, q_m, v_a, v_m: one row per sample (from -T_pre with noncausal, from -P h with preview)."""
    def simulate(self, u: Array, h: float, z0: Sequence[float], guess: Sequence[float] | None = None) -> dict[str, Array]:
        """t, q_a, q_m, v_a, v_m, z at the samples, from rest at z0."""
    def analyze_json(self, configuration: Sequence[float]) -> str: ...
    def analyze(self, configuration: Sequence[float]) -> dict[str, object]: ...
    def identify(self, u: Array, q_m: Array, h: float, names: Sequence[str], order: int = 4) -> dict[str, object]:
        """parameters, std (dicts by name), iterations, condition."""

__all__ = ["FlexdaeError", "ImportedSpec", "Robot", "import_urdf"]

class ImportedSpec(NamedTuple):
    text: str
    notes: list[str]

def import_urdf(urdf: str | os.PathLike[str], elasticity: str | os.PathLike[str], out: str | os.PathLike[str] | None = None) -> ImportedSpec:
    """A robot spec from a URDF and an elasticity overlay (``flexdae import-urdf``)."""
