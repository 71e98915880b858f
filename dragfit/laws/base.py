"""What every force law is, and a fluid model as the sum of laws (docs/model.md section 4).

A law is a frozen dataclass of per-body arrays (one value per segment of an arm, or per body of
the swimmer: the same class serves both) with

- ``name``: its name in the registry and in JSON (``law1``, ``law_n``, ``added_mass``,
  ``tangential``, ``wake``);
- ``sets``: the columns of the general drag row (:data:`~dragfit.laws.formulas.ROW`) it sets,
  or none for added mass, which is inertia;
- :meth:`columns`: those columns' values, given each body's stroke length [m] (only the wake
  uses it);
- :meth:`swimmer`: the law on the swimmer's bodies, the main body first (its quadratic drag of
  Section V) and then every arm's segments;
- ``to_json`` / ``from_json``: its JSON form, ``{"law": name, ...}`` with SI units named;
- a ``fit`` from forces datasets (classmethods of each law's module).

A :class:`FluidModel` is a named sum of laws in which every drag column is set once: its rows
(the parameters of :func:`~dragfit.laws.formulas.drag_force`), its added mass, its memory, its
forces on prescribed kinematics (:meth:`FluidModel.forces`) and its JSON form. Every consumer
(identification, synthetic data, validation, the simulator's two paths, MuJoCo) evaluates a
model through these rows and the formulas, so none re-derives a law.
"""

from __future__ import annotations

import abc
import dataclasses
import math

import numpy as np

from dragfit.errors import FitError, InputError
from dragfit.laws import formulas
from dragfit.laws.formulas import ROW

#: The main body's drag coefficient, lambda_N = lambda_T (Section V of the paper). [kg/m]
BODY_LAMBDA = 0.19

#: The default column values: law (1)'s exponents, no coupling, no memory (coefficients 0).
DEFAULT_ROW = dict(zip(ROW, (0.0, 0.0, *formulas.QUADRATIC_TAIL)))
#: The drag columns that belong to each force component; a model sets each component once.
COMPONENT_COLUMNS = {"N": ("lambda_N", "n_N", "alpha", "inv_length"), "T": ("lambda_T", "n_T", "kappa_c")}


def as_array(name: str, value, n: int | None = None, *, positive: bool = False, finite: bool = True,
             signed: bool = False) -> np.ndarray:
    """Return ``value`` as a (n,) float array, raising InputError naming ``name`` when it is not one.

    Non-negative unless ``signed``; positive if ``positive``; finite unless ``finite`` is False.
    """
    a = np.atleast_1d(np.asarray(value, dtype=float))
    if a.ndim != 1 or (n is not None and a.size != n):
        raise InputError(f"{name}: expected {n if n is not None else 'one'} value(s) per body, got shape {a.shape}")
    if finite and not np.all(np.isfinite(a)):
        raise InputError(f"{name}: expected finite numbers, got {a.tolist()}")
    if (not signed and np.any(a < 0)) or (positive and np.any(a <= 0)):
        raise InputError(f"{name}: expected {'positive' if positive else 'non-negative'} numbers, got {a.tolist()}")
    return a


def json_array(a) -> list:
    """Return an array as a JSON list, infinities as null (a JSON number cannot be infinite)."""
    return [None if not math.isfinite(v) else float(v) for v in np.asarray(a, dtype=float)]


def read_array(doc: dict, key: str, source: str, n: int | None = None, none=None) -> np.ndarray:
    """Return the list ``doc[key]`` as a float array (null as ``none``), InputError naming the field."""
    values = doc.get(key)
    if not isinstance(values, list) or (n is not None and len(values) != n):
        raise InputError(f"{source}: field {key!r}: expected a list of {n if n is not None else ''} numbers, "
                         f"got {values!r}"[:300])
    if not all(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool)) for v in values):
        # "0.2" and true once read as 0.2 and 1.0: a number written as text or a flag is no number
        raise InputError(f"{source}: field {key!r}: expected numbers, got {values!r}"[:300])
    try:
        return np.array([none if v is None else float(v) for v in values], dtype=float)
    except (TypeError, ValueError, OverflowError):  # OverflowError: a 401-digit integer
        raise InputError(f"{source}: field {key!r}: expected numbers, got {values!r}"[:300]) from None


class Law(abc.ABC):
    """Base of the laws: per-body arrays named by the dataclass fields, checked on construction."""

    name = "law"
    sets: tuple[str, ...] = ()
    #: Components ("N", "T") this law may take over from a law that sets both (law (1) with the
    #: tangential law: its F_N, the tangential law's F_T).
    replaces: tuple[str, ...] = ()
    memory = False
    #: Fields and their unit, in order (the JSON form's keys).
    UNITS: dict = {}

    @property
    def n(self) -> int:
        """Number of bodies. [-]"""
        return int(np.size(getattr(self, next(iter(self.UNITS)))))

    @abc.abstractmethod
    def columns(self, stroke_m) -> dict:
        """Return the drag-row columns this law sets, each (n,) float (stroke_m : (n,) [m])."""

    @abc.abstractmethod
    def body_entry(self, body_lambda_N: float, body_lambda_T: float) -> dict:
        """Return this law's values on the swimmer's main body (Section V's quadratic drag)."""

    def swimmer(self, n_arms: int, body_lambda_N: float = BODY_LAMBDA, body_lambda_T: float = BODY_LAMBDA):
        """Return the law on the swimmer's bodies: the main body, then ``n_arms`` copies of the arm."""
        body = self.body_entry(body_lambda_N, body_lambda_T)
        return dataclasses.replace(self, **{f: np.concatenate([[body[f]], np.tile(getattr(self, f), n_arms)])
                                            for f in self.UNITS})

    def subset(self, index):
        """Return the law on the bodies ``index`` only."""
        return dataclasses.replace(self, **{f: np.asarray(getattr(self, f))[index] for f in self.UNITS})

    def to_json(self) -> dict:
        """Return ``{"law": name, "units": {...}, field: [...]}`` (SI; infinite values as null)."""
        return {"law": self.name, "units": dict(self.UNITS), **{f: json_array(getattr(self, f)) for f in self.UNITS}}

    @classmethod
    def from_json(cls, doc: dict, source: str = "law"):
        """Return the law of its JSON form (:meth:`to_json`); InputError naming the field."""
        if not isinstance(doc, dict) or doc.get("law") != cls.name:
            raise InputError(f"{source}: field 'law': expected {cls.name!r}, got {doc.get('law') if isinstance(doc, dict) else doc!r}")
        if "units" in doc and doc["units"] != cls.UNITS:  # a law in other units would be read as SI in silence
            raise InputError(f"{source}: field 'units': {doc['units']!r}; expected {cls.UNITS!r} (SI, as written "
                             "by dragfit)"[:400])
        first = doc.get(next(iter(cls.UNITS)))
        n = len(first) if isinstance(first, list) else 0
        return cls(**{f: read_array(doc, f, source, n, none=cls.NULL.get(f, np.nan)) for f in cls.UNITS})

    #: What a JSON null reads as, per field (default NaN, rejected by the checks).
    NULL: dict = {}


@dataclasses.dataclass(frozen=True, eq=False)
class FluidModel:
    """A named sum of laws over n bodies (segments, or the swimmer's bodies).

    name : str
        The model's name (``law1``, ``law1_added_mass``, ``law_n``, ``wake``, ...).
    laws : tuple of Law
        Each force component (:data:`COMPONENT_COLUMNS`) set by exactly one law, or by one law and
        one that ``replaces`` it (the latter wins); a component no law sets is refused (every model
        has an F_N and an F_T); at most one added mass.
    """

    name: str
    laws: tuple

    def __post_init__(self):
        object.__setattr__(self, "laws", tuple(self.laws))
        if not self.laws:
            raise InputError(f"model {self.name!r}: expected at least one law")
        sizes = {law.n for law in self.laws}
        if len(sizes) != 1:
            raise InputError(f"model {self.name!r}: its laws have {sorted(sizes)} bodies; expected the same number")
        for component, cols in COMPONENT_COLUMNS.items():
            owners = [law for law in self.laws if cols[0] in law.sets]
            taking = [law for law in owners if component in law.replaces]
            if not owners or len(owners) - len(taking) > 1 or len(taking) > 1:
                raise InputError(f"model {self.name!r}: F_{component} is set by {[law.name for law in owners] or 'no law'}; "
                                 "expected exactly one law (and at most one that replaces it)")
        if sum(law.name == "added_mass" for law in self.laws) > 1:
            raise InputError(f"model {self.name!r}: more than one added mass")

    @property
    def n(self) -> int:
        """Number of bodies. [-]"""
        return self.laws[0].n

    @property
    def memory(self) -> bool:
        """True when a law carries a state (the wake model): one state u per body."""
        return any(law.memory for law in self.laws)

    @property
    def homogeneous(self) -> bool:
        """True when the forces are homogeneous of degree 2 in the rates (every exponent 2).

        Then running a gait s times faster is the same run with time divided by s (V ~ omega, forces
        ~ omega^2): the wake's relaxation length is a length, so its time scale l / |v| scales too.
        """
        row = self.rows(np.ones(self.n))
        return bool(np.all(row[:, ROW.index("n_N")] == 2.0) and np.all(row[:, ROW.index("n_T")] == 2.0))

    def law(self, name: str):
        """Return the law called ``name`` in this model, or None."""
        return next((law for law in self.laws if law.name == name), None)

    @property
    def added_mass(self):
        """The model's :class:`~dragfit.laws.added_mass.AddedMass`, or None."""
        return self.law("added_mass")

    def rows(self, stroke_m) -> np.ndarray:
        """Return the drag rows (n, len(ROW)) of every body for stroke lengths ``stroke_m`` (n,) [m]."""
        stroke_m = np.broadcast_to(np.asarray(stroke_m, dtype=float), (self.n,))
        out = np.empty((self.n, len(ROW)))
        for k, column in enumerate(ROW):
            out[:, k] = DEFAULT_ROW[column]
        for law in sorted(self.laws, key=lambda law: bool(law.replaces)):   # replacing laws last
            for column, values in law.columns(stroke_m).items():
                out[:, ROW.index(column)] = values
        return out

    def swimmer(self, n_arms: int, body_lambda_N: float = BODY_LAMBDA,
                body_lambda_T: float = BODY_LAMBDA) -> "FluidModel":
        """Return the model on the swimmer's bodies (main body first, then every arm's segments)."""
        return FluidModel(self.name, tuple(law.swimmer(n_arms, body_lambda_N, body_lambda_T) for law in self.laws))

    def with_laws(self, name: str, *laws) -> "FluidModel":
        """Return a model named ``name`` with ``laws`` replacing the laws of the same name (or added)."""
        names = {law.name for law in laws}
        return FluidModel(name, tuple(law for law in self.laws if law.name not in names) + tuple(laws))

    def forces(self, kin) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(F_N, F_T)`` : (time, segment) float [N] of the model on prescribed kinematics.

        kin : :func:`~dragfit.identify.kinematics.case_kinematics` of a rotation case: the time-resolved
        ``velocity_N``, ``velocity_T`` [m/s], ``dvdt_N`` [m/s^2], ``omega`` [rad/s], the segments'
        centres [m] and the attribute ``stroke_rad`` [rad] (the wake's stroke length is
        ``stroke_rad`` times each centre's distance from the axis). A wake state starts at 0 with
        the run (still water) and follows :func:`~dragfit.laws.formulas.wake_relax` from sample to
        sample at the interval's mean velocity.
        """
        v_N, v_T = kin["velocity_N"].values, kin["velocity_T"].values
        rows = self.rows(kinematic_strokes(kin))
        u = (wake_history(kin["time"].values, v_N, rows[:, ROW.index("alpha")], rows[:, ROW.index("inv_length")])
             if self.memory else np.zeros_like(v_N))
        F_T, F_N = formulas.drag_force(v_T, v_N, u, *rows[:, :ROW.index("alpha")].T)
        if self.added_mass is not None:
            a_T, a_N = formulas.rotation_added_mass_force(self.added_mass.m_N, v_N, kin["dvdt_N"].values,
                                                          kin["omega"].values[:, None])
            F_N, F_T = F_N + a_N, F_T + a_T
        return F_N, F_T

    def to_json(self) -> dict:
        """Return ``{"name": ..., "laws": [each law's JSON form]}``."""
        return {"name": self.name, "laws": [law.to_json() for law in self.laws]}


def after_window(kin: xr.Dataset, window: float) -> xr.Dataset:
    """Return the samples of a case at t >= ``window`` [s]; FitError naming the case if none are left."""
    keep = kin["time"].values >= window
    if not keep.any():
        raise FitError(f"case {kin.attrs['case']}: no samples after the transient window {window:g} s "
                       f"(the last time is {kin['time'].values[-1]:g} s); expected a shorter window")
    return kin.isel(time=keep)


def kinematic_strokes(kin) -> np.ndarray:
    """Return each segment's stroke length [m] (segment,) of a rotation case: ``stroke_rad`` times |r_i|."""
    radius = np.hypot(kin["centre_x"].values, kin["centre_y"].values)
    return float(kin.attrs.get("stroke_rad", math.inf)) * radius


def wake_history(t, v_N, alpha, inv_length, u0=None) -> np.ndarray:
    """Return u : (time, n) float [m/s], the wake state along sampled velocities v_N (time, n) [m/s].

    t : (time,) [s];  alpha, inv_length : (n,) [-], [1/m];  u0 : (n,) initial state, default 0.
    Between samples the velocity is the interval's mean and the state follows the exact solution
    :func:`~dragfit.laws.formulas.wake_relax` (any relaxation rate, however fast, is stable).
    """
    t = np.asarray(t, dtype=float)
    v_N = np.asarray(v_N, dtype=float)
    u = np.empty_like(v_N)
    u[0] = 0.0 if u0 is None else u0
    h = np.diff(t)
    mid = 0.5 * (v_N[1:] + v_N[:-1])
    _history_loop(u, mid, h, np.asarray(alpha, dtype=float) * np.ones(v_N.shape[1]),
                  np.asarray(inv_length, dtype=float) * np.ones(v_N.shape[1]))
    return u


def compiled_formulas() -> dict:
    """Return numba's compilations of :mod:`~dragfit.laws.formulas` (``drag_force``, ``wake_rate``,
    ``wake_relax``), made once; the helpers they call are registered as jitable first."""
    if "formulas" not in _COMPILED:
        import numba
        from numba.extending import overload

        @overload(formulas.signed_power, jit_options={"cache": True})
        def _signed_power(x, n):
            # the same values as formulas.signed_power, bit for bit (its blend is 1 x|x| + 0 ... at n = 2,
            # 0 x|x| + 1 x|x|^(n-1) elsewhere), without the pow a scalar branch need not evaluate
            def branch(x, n):
                if n == 2.0:
                    return x * abs(x)
                return x * abs(x) ** (n - 1.0)
            return branch

        jit = numba.njit(cache=True)
        _COMPILED["formulas"] = {name: jit(getattr(formulas, name)) for name in ("drag_force", "wake_rate", "wake_relax")}
    return _COMPILED["formulas"]


def _history_loop_py(u, mid, h, alpha, inv_length):
    for k in range(h.size):
        for i in range(u.shape[1]):
            u[k + 1, i] = _relax(u[k, i], mid[k, i], alpha[i], inv_length[i], h[k])


_relax = formulas.wake_relax
_COMPILED = {}


def _history_loop(u, mid, h, alpha, inv_length):
    """The sample loop of :func:`wake_history`, compiled by numba on first use (fits call it thousands of times)."""
    global _relax
    if "loop" not in _COMPILED:
        try:
            import numba
        except ImportError:  # pragma: no cover - numba is a dependency; the same loop runs in Python
            _COMPILED["loop"] = _history_loop_py
        else:
            _relax = compiled_formulas()["wake_relax"]
            _COMPILED["loop"] = numba.njit(cache=True)(_history_loop_py)
    _COMPILED["loop"](u, mid, h, alpha, inv_length)
