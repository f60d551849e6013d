"""Interfaces that plugins implement: constitutive laws, failure mechanisms, DEM back-ends.

Each implementation is a class with a unique ``name`` (lower-case, ``[a-z0-9.-]``),
a one-line ``title`` and optional ``references``. The host instantiates it without
arguments.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import BaseModel, ConfigDict

if TYPE_CHECKING:  # pragma: no cover
    from earthpressure.core.models import Scene
    from earthpressure.core.results import Result
    from earthpressure.dem.engine import DEMEngine, EngineSetup, EngineState

__all__ = [
    "Applicability",
    "ConstitutiveLaw",
    "DEMBackend",
    "DEMResult",
    "ExperimentSpec",
    "FailureMechanism",
    "ParameterModel",
    "ProgressCallback",
]

#: ``progress(done, total, message)``: called by long computations; never prints.
ProgressCallback = Callable[[float, float, str], None]


class ParameterModel(BaseModel):
    """Base of the parameter models of laws, mechanisms and experiments (extra="forbid").

    A constitutive law declares its model as a nested class named ``Params``::

        class MyLaw(ConstitutiveLaw):
            class Params(ParameterModel):
                friction_angle: float

    ``defer_build``: a plugin's parameter model is compiled on first use, not when the
    plugin is loaded (an analytical solve loads every plugin).
    """

    model_config = ConfigDict(extra="forbid", frozen=True, defer_build=True)


def __getattr__(name: str) -> Any:
    # the base class was called Params, the name laws give their nested model: renamed
    # so that ``ConstitutiveLaw.Params`` no longer shadows it
    if name == "Params":
        from earthpressure._deprecation import warn_deprecated

        warn_deprecated(
            "earthpressure.core.interfaces.Params", "earthpressure.core.interfaces.ParameterModel"
        )
        return ParameterModel
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True, slots=True)
class Applicability:
    """Whether a mechanism applies to a scene, and if not, why."""

    ok: bool
    reason: str = ""
    #: True when the mechanism is exact (not an approximation) for this scene.
    exact: bool = True

    def __bool__(self) -> bool:
        return self.ok

    @classmethod
    def yes(cls, reason: str = "", exact: bool = True) -> Applicability:
        return cls(True, reason, exact)

    @classmethod
    def no(cls, reason: str) -> Applicability:
        return cls(False, reason, False)


class _Named(ABC):
    name: ClassVar[str]
    title: ClassVar[str] = ""
    references: ClassVar[tuple[str, ...]] = ()


class ConstitutiveLaw(_Named):
    """Mobilised friction angle of a soil as a function of strain or displacement.

    A law is built from its ``Params`` (a :class:`ParameterModel` subclass) and evaluated
    vectorised: :meth:`friction_angle` takes arrays and broadcasts.
    """

    #: The law's parameter model (a nested ``class Params(ParameterModel)``).
    Params: ClassVar[type[ParameterModel]]

    @abstractmethod
    def friction_angle(self, params: ParameterModel, strain: ArrayLike) -> NDArray[np.float64]:
        """Mobilised friction angle [deg] at axial ``strain`` [-] (post-peak laws: any strain).

        For a wall, the paper's eq. 10 uses the strain ε = S/B.
        """


class FailureMechanism(_Named):
    """A limit-equilibrium (or other) solution for the thrust on a wall.

    Besides :meth:`applies` and :meth:`solve`, a mechanism may declare capabilities that
    the library reaches through the plugin host, whoever provides the mechanism:

    - ``vectorised = True`` and :meth:`solve_many`: arrays of scenes in one call;
      :func:`earthpressure.sweep` uses it (otherwise it solves scene by scene);
    - ``displacement_curve = True`` and :meth:`thrust_displacement_curve`: the thrust
      against the wall displacement; :func:`earthpressure.curve` uses it.

    The host refuses a mechanism that declares a capability without implementing it.
    ``reference`` names an independent numerical solution of the same model (see
    :mod:`earthpressure.testing.oracles`), which ``earthpressure report`` measures the
    mechanism's error against and the contract kit checks.
    """

    #: Modes ("active", "passive", "at-rest") this mechanism can treat.
    modes: ClassVar[tuple[str, ...]] = ()
    #: Relative cost rank for ``--mechanism auto`` (lower is cheaper).
    cost: ClassVar[int] = 10
    #: True when :meth:`solve_many` solves columns of scenes at once.
    vectorised: ClassVar[bool] = False
    #: True when :meth:`solve_many` splits long columns into blocks itself, so that its
    #: temporaries do not grow with the number of rows: :func:`earthpressure.sweep` then
    #: gives it every row in one call rather than blocks of 65536 rows (which costs a
    #: copy of every result column and the page faults of fresh arrays for every block).
    blocks_itself: ClassVar[bool] = False
    #: True when :meth:`thrust_displacement_curve` gives E(S).
    displacement_curve: ClassVar[bool] = False
    #: ``"package.module:function"`` of an oracle ``(scene) -> Reference`` that solves the
    #: same model by another numerical route (:mod:`earthpressure.testing.oracles`), or
    #: None; imported only when asked for.
    reference: ClassVar[str | None] = None

    @abstractmethod
    def applies(self, scene: Scene) -> Applicability:
        """Whether ``solve(scene)`` is meaningful, and if not, the reason."""

    @abstractmethod
    def solve(self, scene: Scene) -> Result:
        """Solve the scene. Raises ``MechanismNotApplicableError`` with the reason if it cannot."""

    def solve_many(self, columns: Mapping[str, ArrayLike], *, mode: str) -> dict[str, NDArray[Any]]:
        """Solve many scenes of one ``mode`` at once (when ``vectorised``).

        ``columns`` are the keys of :func:`earthpressure.core.models.scene_columns`
        (dotted scene paths, absent values as what they mean, plus
        ``"peak_displacement"`` Sp in m), each a scalar or a 1-D array, broadcasting
        to the number of rows. Returns result columns named like the attributes of
        :class:`~earthpressure.core.results.Result` (``thrust``, ``horizontal_thrust``,
        ``coefficient``, ``slip_angle``, ``friction_angle``, ``application_height``, ...),
        each broadcasting to the rows; row i must equal ``solve`` of scene i. Raises
        ``InvalidInputError`` naming the first row the mechanism does not treat
        (``soil.cohesion[3] = 5.0 is invalid: expected 0 for coulomb``).
        """
        raise NotImplementedError(f"mechanism {self.name!r} is not vectorised")

    def thrust_displacement_curve(
        self, scene: Scene, displacements: ArrayLike
    ) -> dict[str, NDArray[np.float64]]:
        """E(S) at the wall ``displacements`` [m] (when ``displacement_curve``).

        Returns columns ``displacement``, ``thrust``, ``horizontal_thrust`` and
        ``friction_angle`` (the angle mobilised at each S), one row per displacement.
        """
        raise NotImplementedError(f"mechanism {self.name!r} gives no displacement curve")

    @classmethod
    def capability_errors(cls) -> list[str]:
        """What the class declares but does not implement (empty when consistent)."""
        errors = []
        for flag, method in (
            ("vectorised", "solve_many"),
            ("displacement_curve", "thrust_displacement_curve"),
        ):
            if getattr(cls, flag) and getattr(cls, method) is getattr(FailureMechanism, method):
                errors.append(f"declares {flag} = True but does not implement {method}()")
        return errors


class ExperimentSpec(ParameterModel):
    """Base of a DEM experiment specification; ``kind`` names the experiment."""

    kind: str


@dataclass(slots=True)
class DEMResult:
    """What a DEM run returns.

    Attributes
    ----------
    histories:
        Named time series (same length), e.g. ``"axial_strain"``, ``"sigma1"``.
    fields:
        Named per-particle arrays of the final state (``"x"``, ``"y"``, ``"radius"``, ...).
    summary:
        JSON-ready scalars (peak values, steps, wall time, ...).
    files:
        Paths written to the output directory, by role.
    """

    histories: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    fields: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    summary: dict[str, Any] = field(default_factory=dict)
    files: dict[str, Path] = field(default_factory=dict)


class DEMBackend(_Named):
    """A discrete-element engine: it creates :class:`earthpressure.dem.engine.DEMEngine`
    instances, on which the experiments of :mod:`earthpressure.dem` run.

    An experiment runs on every back-end whose ``capabilities`` cover what it needs
    (``earthpressure.dem.engine.CAPABILITIES``); ``options`` are the run options the
    back-end accepts (``threads``, ``ranks``), each with its help text.
    """

    #: What the back-end's engines can do (keys of ``earthpressure.dem.engine.CAPABILITIES``).
    capabilities: ClassVar[frozenset[str]] = frozenset()
    #: Run options the back-end accepts, with their help.
    options: ClassVar[dict[str, str]] = {}

    def available(self) -> Applicability:
        """Whether the back-end's dependencies are importable (default: yes)."""
        return Applicability.yes()

    def check_options(self, options: Mapping[str, Any]) -> None:
        """Refuse run options the back-end cannot honour (``InvalidInputError`` naming the
        option and its valid range), before a run starts (default: names in ``options``)."""
        from earthpressure.errors import InvalidInputError

        for k, v in options.items():
            if k not in self.options:
                valid = ", ".join(self.options) or "none"
                raise InvalidInputError(k, v, f"an option of the {self.name} back-end ({valid})")

    @abstractmethod
    def create_engine(self, setup: EngineSetup, **options: Any) -> DEMEngine:
        """A new engine of ``setup`` (raises ``BackendUnavailableError`` if not available)."""

    @abstractmethod
    def restore_engine(self, state: EngineState, **options: Any) -> DEMEngine:
        """An engine continuing a saved one (:meth:`DEMEngine.state`) bit for bit."""

    def run(
        self,
        spec: ExperimentSpec,
        *,
        out_dir: Path | None = None,
        progress: ProgressCallback | None = None,
        options: Mapping[str, Any] | None = None,
    ) -> DEMResult:
        """Run the experiment ``spec.kind`` on this back-end (see
        :func:`earthpressure.dem.run_experiment`)."""
        from earthpressure.dem import run_experiment

        return run_experiment(spec, backend=self, out_dir=out_dir, progress=progress,
                              options=options)  # fmt: skip
