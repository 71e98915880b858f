"""What every force law is, and a fluid model as the sum of laws (docs/model.md section 4).

A law is a frozen dataclass of per-body arrays (one value per segment of an arm, or per body of
the swimmer: the same class serves both) with

- ``name``: its name in the registry and in JSON (``law1``, ``law_n``, ``added_mass``,
  ``tangential``, ``wake``);
- ``sets``: the columns of the general drag row (:data:`~dragfit.laws.formulas.ROW`) it sets,
  or none for added mass, which is inertia; ``replaces``: those it may take over from another law
  (a memory's lambda_N over law (1)'s, the tangential law's lambda_T);
- :meth:`columns`: those columns' values, given each body's stroke length and distance from its
  arm's base [m] (only a memory's relaxation length uses them: :class:`MemoryLaw`);
- :meth:`swimmer`: the law on the swimmer's bodies, the main body first (its quadratic drag of
  Section V) and then every arm's segments;
- ``to_json`` / ``from_json``: its JSON form, ``{"law": name, ...}`` with SI units named;
- a ``fit`` from forces datasets (classmethods of each law's module).

A :class:`FluidModel` is a named sum of laws (its terms) in which every drag column is set once: its rows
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
from dragfit.laws.formulas import ROW, STATE

#: The main body's drag coefficient, lambda_N = lambda_T (Section V of the paper). [kg/m]
BODY_LAMBDA = 0.19

#: The default column values: law (1)'s exponents, no coupling, no memory (coefficients 0).
DEFAULT_ROW = dict(zip(ROW, (0.0, 0.0, *formulas.QUADRATIC_TAIL)))
#: The columns every model must set: each body needs a normal and a tangential drag.
REQUIRED = ("lambda_N", "lambda_T")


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
    #: Columns this law may take over from a law that sets them too (law (1) with the tangential law:
    #: its lambda_T, n_T; with a memory: its lambda_N, n_N).
    replaces: tuple[str, ...] = ()
    memory = False
    #: Fields and their unit, in order (the JSON form's keys).
    UNITS: dict = {}

    @property
    def n(self) -> int:
        """Number of bodies. [-]"""
        return int(np.size(getattr(self, next(iter(self.UNITS)))))

    @abc.abstractmethod
    def columns(self, stroke_m, radius_m) -> dict:
        """Return the drag-row columns this law sets, each (n,) float.

        stroke_m, radius_m : (n,) each body's stroke length (its centre's path between reversals) and
        its centre's distance from its arm's base [m]; only a memory's relaxation length uses them.
        """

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


class MemoryLaw(Law):
    """A law with a state per body, the normal velocity u of the water the body set moving.

    Its state columns (:data:`~dragfit.laws.formulas.STATE`) are dimensionless coefficients over a
    relaxation length L = a r + b l per body, r its centre's distance from its arm's base and l its
    stroke [m]: :meth:`relaxation` gives (a, b), :meth:`state_coefficients` the coefficients, so a
    consumer that learns the stroke only at run time (the MuJoCo script) forms the same columns.
    """

    memory = True

    @abc.abstractmethod
    def relaxation(self) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(a, b)`` : (n,) float each, L = a r + b l (0 or an infinite a, b: no memory there). [-]"""

    @abc.abstractmethod
    def state_coefficients(self) -> dict:
        """Return the state columns times L, ``{column: (n,) float}`` [-]."""

    @abc.abstractmethod
    def drag_columns(self) -> dict:
        """Return the drag columns (lambda_N, n_N) this memory sets, each (n,) float."""

    def columns(self, stroke_m, radius_m) -> dict:
        inv = inverse_length(*self.relaxation(), stroke_m, radius_m)
        return {**self.drag_columns(), **{c: v * inv for c, v in self.state_coefficients().items()}}


def inverse_length(a, b, stroke_m, radius_m) -> np.ndarray:
    """Return 1 / L = 1 / (a r + b l) [1/m] per body, 0 where there is no memory (L zero or infinite).

    a, b : (n,) [-];  stroke_m l, radius_m r : (n,) [m].
    """
    a, b, stroke_m, radius_m = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (a, b, stroke_m, radius_m)))
    with np.errstate(invalid="ignore"):
        length = np.where(np.isfinite(a), a, np.inf) * radius_m + np.where(np.isfinite(b), b, np.inf) * stroke_m
    use = np.isfinite(length) & (length > 0)
    return np.where(use, 1.0 / np.where(use, length, 1.0), 0.0)


@dataclasses.dataclass(frozen=True, eq=False)
class FluidModel:
    """A named sum of laws (its terms) over n bodies (segments, or the swimmer's bodies).

    name : str
        The model's name (``law1``, ``law1+coupling``, ``inflow``, ...).
    laws : tuple of Law
        Every column of the drag row set by at most one law, or by one law and one that
        ``replaces`` it there (the latter wins); lambda_N and lambda_T set (every model has an F_N
        and an F_T); at most one memory and one added mass.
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
        for kind, count in (("memory", sum(law.memory for law in self.laws)),
                            ("added mass", sum(law.name == "added_mass" for law in self.laws))):
            if count > 1:
                raise InputError(f"model {self.name!r}: more than one {kind}")
        for column in ROW:
            owners = [law for law in self.laws if column in law.sets]
            taking = [law for law in owners if column in law.replaces]
            if len(owners) - len(taking) > 1 or len(taking) > 1 or (column in REQUIRED and not owners):
                raise InputError(f"model {self.name!r}: {column} is set by {[law.name for law in owners] or 'no law'}; "
                                 "expected exactly one law (and at most one that replaces it)")

    @property
    def n(self) -> int:
        """Number of bodies. [-]"""
        return self.laws[0].n

    @property
    def memory(self) -> bool:
        """True when a law carries a state (a memory): one state u per body."""
        return any(law.memory for law in self.laws)

    @property
    def homogeneous(self) -> bool:
        """True when the forces are homogeneous of degree 2 in the rates (every exponent 2).

        Then running a gait s times faster is the same run with time divided by s (V ~ omega, forces
        ~ omega^2): a memory's relaxation length is a length, so its time scale L / |v| scales too.
        """
        row = self.rows(np.ones(self.n), np.ones(self.n))
        return bool(np.all(row[:, ROW.index("n_N")] == 2.0) and np.all(row[:, ROW.index("n_T")] == 2.0))

    def law(self, name: str):
        """Return the law called ``name`` in this model, or None."""
        return next((law for law in self.laws if law.name == name), None)

    @property
    def terms(self) -> tuple:
        """The names of its laws, in order (the terms the model is the sum of)."""
        return tuple(law.name for law in self.laws)

    @property
    def added_mass(self):
        """The model's :class:`~dragfit.laws.added_mass.AddedMass`, or None."""
        return self.law("added_mass")

    @property
    def memory_law(self):
        """The model's :class:`MemoryLaw`, or None."""
        return next((law for law in self.laws if law.memory), None)

    def rows(self, stroke_m, radius_m=None) -> np.ndarray:
        """Return the drag rows (n, len(ROW)) of every body.

        stroke_m, radius_m : (n,) each body's stroke length and its centre's distance from its arm's
        base [m] (:meth:`MemoryLaw.columns`; radius None: 0).
        """
        stroke_m = np.broadcast_to(np.asarray(stroke_m, dtype=float), (self.n,))
        radius_m = np.broadcast_to(np.asarray(0.0 if radius_m is None else radius_m, dtype=float), (self.n,))
        out = np.empty((self.n, len(ROW)))
        for k, column in enumerate(ROW):
            out[:, k] = DEFAULT_ROW[column]
        for law in sorted(self.laws, key=lambda law: bool(law.replaces)):   # replacing laws last
            for column, values in law.columns(stroke_m, radius_m).items():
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

    def without(self, name: str, *terms) -> "FluidModel":
        """Return a model named ``name`` without the laws called ``terms``."""
        return FluidModel(name, tuple(law for law in self.laws if law.name not in terms))

    def kinematic_rows(self, kin) -> np.ndarray:
        """Return the rows (segment, len(ROW)) on a case's kinematics (:func:`kinematic_strokes`, :func:`kinematic_radii`)."""
        return self.rows(kinematic_strokes(kin), kinematic_radii(kin))

    def state(self, kin) -> np.ndarray:
        """Return the memory state u : (time, segment) float [m/s] along a case's kinematics (0 without memory).

        It starts at 0 with the run (still water) and follows :func:`state_history`.
        """
        v_N = kin["velocity_N"].values
        if not self.memory:
            return np.zeros_like(v_N)
        rows = self.kinematic_rows(kin)
        return state_history(kin["time"].values, kin["velocity_T"].values, v_N, rows[:, ROW.index(STATE[0]):])

    def forces(self, kin) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(F_N, F_T)`` : (time, segment) float [N] of the model on prescribed kinematics.

        kin : :func:`~dragfit.identify.kinematics.case_kinematics` of a rotation case: the time-resolved
        ``velocity_N``, ``velocity_T`` [m/s] relative to the water, ``dvdt_N`` [m/s^2], ``omega`` [rad/s],
        the segments' centres [m] and the attribute ``stroke_rad`` [rad]. The memory state follows
        :meth:`state`; the added mass is Kirchhoff's, -d/dt (m_a v_N n)
        (:func:`~dragfit.laws.formulas.rotation_added_mass_force`).
        """
        v_N, v_T = kin["velocity_N"].values, kin["velocity_T"].values
        rows = self.kinematic_rows(kin)
        F_T, F_N = formulas.drag_force(v_T, v_N, self.state(kin), *rows[:, :ROW.index(STATE[0])].T)
        if self.added_mass is not None:
            a_T, a_N = formulas.rotation_added_mass_force(self.added_mass.m_N, v_N, kin["dvdt_N"].values,
                                                          kin["omega"].values[:, None])
            F_N, F_T = F_N + a_N, F_T + a_T
        return F_N, F_T

    def to_json(self) -> dict:
        """Return ``{"name": ..., "laws": [each law's JSON form]}``."""
        return {"name": self.name, "laws": [law.to_json() for law in self.laws]}


def after_window(kin, window: float):
    """Return the samples of a case at t >= ``window`` [s]; FitError naming the case if none are left."""
    keep = kin["time"].values >= window
    if not keep.any():
        raise FitError(f"case {kin.attrs['case']}: no samples after the transient window {window:g} s "
                       f"(the last time is {kin['time'].values[-1]:g} s); expected a shorter window")
    return kin.isel(time=keep)


def kinematic_strokes(kin) -> np.ndarray:
    """Return each segment's stroke length [m] (segment,) of a rotation case: ``stroke_rad`` times |r_i|."""
    return float(kin.attrs.get("stroke_rad", math.inf)) * kinematic_radii(kin)


def kinematic_radii(kin) -> np.ndarray:
    """Return each segment centre's distance from the rotation axis [m] (segment,): its arm's base is on the axis."""
    return np.hypot(kin["centre_x"].values, kin["centre_y"].values)


def state_history(t, v_T, v_N, state_rows, u0=None) -> np.ndarray:
    """Return u : (time, n) float [m/s], the memory state along sampled velocities v_T, v_N (time, n) [m/s].

    t : (time,) [s];  state_rows : (n, 4) the rows' :data:`~dragfit.laws.formulas.STATE` columns
    [1/m];  u0 : (n,) initial state, default 0 (still water). Between samples the velocity is the
    interval's mean and the state follows :func:`~dragfit.laws.formulas.state_step` (sub-stepped:
    any relaxation rate, however fast, is stable).
    """
    t = np.asarray(t, dtype=float)
    v_N, v_T = np.asarray(v_N, dtype=float), np.broadcast_to(np.asarray(v_T, dtype=float), np.shape(v_N))
    u = np.empty_like(v_N)
    u[0] = 0.0 if u0 is None else u0
    rows = np.ascontiguousarray(np.broadcast_to(np.asarray(state_rows, dtype=float), (v_N.shape[1], len(STATE))))
    _history_loop(u, np.ascontiguousarray(0.5 * (v_T[1:] + v_T[:-1])), np.ascontiguousarray(0.5 * (v_N[1:] + v_N[:-1])),
                  np.diff(t), rows)
    return u


def compiled_formulas() -> dict:
    """Return numba's compilations of :mod:`~dragfit.laws.formulas` (``drag_force``, ``state_rate``,
    ``state_step``, ``state_stiffness``), made once; the helpers they call are registered as jitable first."""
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

        @overload(formulas.state_rate, jit_options={"cache": True})
        def _state_rate(v_T, v_N, u, drive, entrain, decay_N, decay_V):
            return formulas.state_rate            # called by state_step: the same function, jitable there

        @overload(formulas.state_stiffness, jit_options={"cache": True})
        def _state_stiffness(v_T, v_N, u, drive, decay_N, decay_V):
            return formulas.state_stiffness

        jit = numba.njit(cache=True)
        _COMPILED["formulas"] = {name: jit(getattr(formulas, name))
                                 for name in ("drag_force", "state_rate", "state_step", "state_stiffness")}
    return _COMPILED["formulas"]


def state_steps(u, v_T, v_N, state_rows, h: float) -> np.ndarray:
    """Return the memory states u (n,) [m/s] after ``h`` [s] at the constant velocities v_T, v_N (n,) [m/s].

    state_rows : (n, 4) the rows' :data:`~dragfit.laws.formulas.STATE` columns [1/m]; each body by
    :func:`~dragfit.laws.formulas.state_step` (for a consumer that advances the state itself, the
    PyElastica forcing), compiled with the sample loop of :func:`state_history`.
    """
    u = np.array(u, dtype=float).reshape(1, -1)
    out = np.empty((2, u.shape[1]))
    out[0] = u[0]
    rows = np.ascontiguousarray(np.asarray(state_rows, dtype=float))
    _history_loop(out, np.asarray(v_T, dtype=float).reshape(1, -1), np.asarray(v_N, dtype=float).reshape(1, -1),
                  np.array([float(h)]), rows)
    return out[1]


def _history_loop_py(u, mid_T, mid_N, h, rows):
    for k in range(h.size):
        for i in range(u.shape[1]):
            u[k + 1, i] = _step(u[k, i], mid_T[k, i], mid_N[k, i], rows[i, 0], rows[i, 1], rows[i, 2], rows[i, 3], h[k])


_step = formulas.state_step
_COMPILED = {}


def _history_loop(u, mid_T, mid_N, h, rows):
    """The sample loop of :func:`state_history`, compiled by numba on first use (fits call it thousands of times)."""
    global _step
    if "loop" not in _COMPILED:
        try:
            import numba
        except ImportError:  # pragma: no cover - numba is a dependency; the same loop runs in Python
            _COMPILED["loop"] = _history_loop_py
        else:
            _step = compiled_formulas()["state_step"]
            _COMPILED["loop"] = numba.njit(cache=True)(_history_loop_py)
    _COMPILED["loop"](u, mid_T, mid_N, h, rows)
