"""flexdae from Python: model-based feedforward for elastic robot manipulators.

A :class:`Robot` is a spec (YAML) with the generated model of its structure
(``make generate ROBOT=spec.yaml`` writes it). Its methods run the same code as
the ``flexdae`` command line, take and return numpy arrays, and raise
:class:`FlexdaeError` with the command line's messages.
"""

import json

from ._native import FlexdaeError
from ._native import Robot as _NativeRobot

__all__ = ["FlexdaeError", "Robot"]


class Robot(_NativeRobot):
    """A robot spec and its generated model; ``parameters`` (a dict of
    name to value) replace the spec's values."""

    def analyze(self, configuration):
        """The model linearised at rest with the actuated DOFs at
        ``configuration``: modes with the motors free and locked, the
        transmission zeros of ``u -> Z``, the minimum-phase verdict and the
        decoupling matrix's rank and singular values (``flexdae analyze``)."""
        return json.loads(self.analyze_json(list(configuration)))
